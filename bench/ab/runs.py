"""The options of an A/B run, blocks of steps of two envs interleaved in one process (the order
swapped every round, timed on CPU time), and the report."""

from __future__ import annotations

import argparse
import statistics
import time

import torch


def ab_parser(doc: str, what: str, rounds: int, block: int) -> argparse.ArgumentParser:
    """The options of an A/B of ``what`` (the base from a git revision, B cars, rounds)."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--base", required=True, help=f"git revision of the other {what}")
    parser.add_argument("--track", default="track1")
    parser.add_argument("--batch", type=int, default=64, help="cars per env")
    parser.add_argument("--rounds", type=int, default=rounds)
    parser.add_argument("--block", type=int, default=block, help="steps per block")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    return parser


def parse_ab_args(parser: argparse.ArgumentParser) -> argparse.Namespace:
    """Parsed and checked options; sets torch's thread count."""
    args = parser.parse_args()
    for name in ("batch", "rounds", "block", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    torch.set_num_threads(args.threads)
    return args


def interleaved_ms_per_step(envs: dict, args: argparse.Namespace) -> dict[str, list[float]]:
    """Per round, each env's ms per ``step_and_maybe_reset`` over a block of ``args.block``
    steps of the same random actions, the two blocks one right after the other."""
    generator = torch.Generator().manual_seed(0)
    actions = torch.randint(0, 6, (256, args.batch), generator=generator)
    tds, steps = {}, dict.fromkeys(envs, 0)
    for side, env in envs.items():
        env.set_seed(0)
        tds[side] = env.reset()

    def run(side: str, n: int) -> None:
        env, td = envs[side], tds[side]
        for _ in range(n):
            td.set("action", actions[steps[side] % len(actions)])
            _, td = env.step_and_maybe_reset(td)
            steps[side] += 1
        tds[side] = td

    for side in envs:  # warm up
        run(side, 2 * args.block)
    times: dict[str, list[float]] = {side: [] for side in envs}
    sides = list(envs)
    for round_ in range(args.rounds):
        for side in sides if round_ % 2 == 0 else sides[::-1]:
            start = time.process_time()
            run(side, args.block)
            times[side].append(1e3 * (time.process_time() - start) / args.block)
    return times


def report(args: argparse.Namespace, times: dict, labels: dict, figure: str, pixels=True) -> None:
    """Each side's median ms per step and the last line ``figure=S``: the median over rounds of
    base time / this checkout's time (sides "base" and "this")."""
    print(
        f"{args.track}, B={args.batch} {'with' if pixels else 'without'} pixels, {args.rounds} "
        f"rounds of {args.block} steps, {args.threads} thread(s), CPU time"
    )
    for side, label in labels.items():
        print(f"  {label}: median {statistics.median(times[side]):.3f} ms per step")
    speedup = statistics.median(b / t for b, t in zip(times["base"], times["this"], strict=True))
    print(f"{figure}={speedup:.3f}")
