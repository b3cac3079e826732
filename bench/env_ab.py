"""A/B of the whole stand-in: this checkout's ``ProceduralRacingEnv`` against a git revision's, in
one process.

The package as of ``--base`` (``git archive`` into a temporary directory) is imported first and
its modules moved aside in ``sys.modules``, then this checkout's: each env keeps the code it was
built with. Both run the same random actions through ``step_and_maybe_reset``, in blocks of
``--block`` steps that alternate between them (order swapped every round), so that both meet the
same phases of a shared VM whose speed drifts within seconds. Prints each side's median ms per
step (CPU time) and the last line ``env_ab_speedup=S``: the median over rounds of base time /
this checkout's time (S > 1: this checkout is faster). Unlike ``camera_ab.py`` every part of
the env is swapped, so the figure includes the dynamics, sensors, resets and TorchRL layer.

Run: ``PYTHONPATH=. python bench/env_ab.py --base HEAD~1`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import importlib
import io
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

PACKAGE = "torchrl_srl"


def import_base(rev: str, folder: Path):
    """``ProceduralRacingEnv`` of the package as of git revision ``rev`` (extracted into
    ``folder``); the base's modules stay in ``sys.modules`` under ``base_`` names."""
    try:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", rev, PACKAGE], capture_output=True, check=True
        ).stdout
    except subprocess.CalledProcessError as err:
        message = err.stderr.decode().strip()
        raise SystemExit(f"--base {rev!r}: git archive failed: {message}") from err
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    if any(name == PACKAGE or name.startswith(PACKAGE + ".") for name in sys.modules):
        raise SystemExit(f"{PACKAGE} was imported before the base: run this script directly")
    sys.path.insert(0, str(folder))
    try:
        env_class = importlib.import_module(f"{PACKAGE}.envs.procedural").ProceduralRacingEnv
    finally:
        sys.path.pop(0)
    for name in [n for n in sys.modules if n == PACKAGE or n.startswith(PACKAGE + ".")]:
        sys.modules["base_" + name] = sys.modules.pop(name)
    return env_class


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", required=True, help="git revision of the other env")
    parser.add_argument("--track", default="track1")
    parser.add_argument("--batch", type=int, default=64, help="cars per env")
    parser.add_argument("--rounds", type=int, default=24)
    parser.add_argument("--block", type=int, default=100, help="steps per block")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--no-pixels", dest="pixels", action="store_false")
    args = parser.parse_args()
    for name in ("batch", "rounds", "block", "threads"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")

    with tempfile.TemporaryDirectory() as folder:
        base_class = import_base(args.base, Path(folder))
        import torch

        from torchrl_srl.envs.procedural import ProceduralRacingEnv

        torch.set_num_threads(args.threads)
        envs = {
            args.base: base_class(args.track, batch_size=args.batch, pixels=args.pixels),
            "this checkout": ProceduralRacingEnv(
                args.track, batch_size=args.batch, pixels=args.pixels
            ),
        }
        generator = torch.Generator().manual_seed(0)
        actions = torch.randint(0, 6, (256, args.batch), generator=generator)
        tds = {}
        for name, env in envs.items():
            env.set_seed(0)
            tds[name] = env.reset()

        def run(name: str, first: int) -> None:
            env, td = envs[name], tds[name]
            for i in range(first, first + args.block):
                td.set("action", actions[i % len(actions)])
                _, td = env.step_and_maybe_reset(td)
            tds[name] = td

        for name in envs:  # warm up
            run(name, 0)
        times: dict[str, list[float]] = {name: [] for name in envs}
        for round_ in range(args.rounds):
            order = list(envs) if round_ % 2 == 0 else list(envs)[::-1]
            for name in order:
                start = time.process_time()
                run(name, round_ * args.block)
                times[name].append((time.process_time() - start) * 1e3 / args.block)
    print(
        f"{args.track}, B={args.batch} {'with' if args.pixels else 'without'} pixels, "
        f"{args.rounds} rounds of {args.block} steps, {args.threads} thread(s), CPU time"
    )
    for name, values in times.items():
        print(f"  {name}: median {statistics.median(values):.3f} ms per step")
    base, new = times[args.base], times["this checkout"]
    print(f"env_ab_speedup={statistics.median(b / n for b, n in zip(base, new, strict=True)):.3f}")


if __name__ == "__main__":
    main()
