"""Learning check (issue 5): do rl and alt learn to drive track1 on the stand-in with all sensors?

Runs each method's recipe config (paper settings: K = k = 16, epsilon 0.15, Adam 3e-4, ...) for
``--steps`` env steps, in parallel processes with one torch thread each, then prints per method
the normalised training performance reached (the paper's §IV scale for track1, computed over
these runs: 0 = mean first-episode reward, 1 = best episode), the env steps it took to reach 90%
of that, and the test-track evaluations (mean reward per step; the paper's normalisation of test
tracks needs training runs on those tracks, which this check does not make). Writes the
learning-curve figure.

    python bench/learning_check.py --steps 30000
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from torchrl_srl.experiments import normalised_performance, track_scales

ROOT = Path(__file__).resolve().parents[1]


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def _moving_average(values: np.ndarray, window: int) -> np.ndarray:
    window = max(1, min(window, len(values)))
    kernel = np.ones(window) / window
    return np.convolve(values, kernel, mode="valid")


def _scripted_reference(track: str, max_speed_mps: float) -> tuple[float, int]:
    """Mean reward per step and length of one episode of the scripted lane keeper (ground truth
    inputs, brakes above ``max_speed_mps``): what "driving the track" looks like on this scale."""
    from torchrl_srl.envs import ProceduralRacingEnv
    from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy

    env = ProceduralRacingEnv(track, pixels=False)
    env.set_seed(0)
    rollout = env.rollout(5000, LaneKeepingPolicy(max_speed_mps=max_speed_mps))
    return rollout["next", "reward"].mean().item(), rollout.numel()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--methods", nargs="+", default=["rl", "alt"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--eval-interval", type=int, default=10000)
    parser.add_argument("--run-root", type=Path, default=ROOT / "runs" / "learning_check")
    parser.add_argument(
        "--figure", type=Path, default=ROOT / "docs" / "images" / "learning_curve.png"
    )
    parser.add_argument("--window", type=int, default=10, help="episodes in the moving average")
    parser.add_argument(
        "overrides", nargs="*", help="extra Hydra overrides for every run, e.g. rl.reward_scale=1"
    )
    parser.add_argument(
        "--analyse-only",
        action="store_true",
        help="launch nothing: analyse the runs already under --run-root (e.g. cut short)",
    )
    args = parser.parse_args()

    start = time.perf_counter()
    if args.analyse_only:
        run_dirs = {m: args.run_root / f"{m}_seed{args.seed}" for m in args.methods}
        _analyse(args, run_dirs, wall_s=None)
        return
    args.run_root.mkdir(parents=True, exist_ok=True)
    logs = contextlib.ExitStack()
    procs = {}
    for method in args.methods:
        run_dir = args.run_root / f"{method}_seed{args.seed}"
        command = [
            sys.executable,
            str(ROOT / "recipes" / f"{method}_torcs.py"),
            f"total_steps={args.steps}",
            f"seed={args.seed}",
            f"threads={args.threads}",
            f"eval.interval_steps={args.eval_interval}",
            f"checkpoint.interval_steps={args.steps}",
            f"run_dir={run_dir}",
            "logger.progress_bar=false",
            *args.overrides,
        ]
        log = logs.enter_context((args.run_root / f"{method}.log").open("w"))
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env)
        procs[method] = (proc, run_dir)
    for method, (proc, _) in procs.items():
        if proc.wait() != 0:
            raise SystemExit(f"{method} run failed: see {args.run_root / (method + '.log')}")
    logs.close()
    _analyse(args, {m: d for m, (_, d) in procs.items()}, wall_s=time.perf_counter() - start)


def _analyse(args, run_dirs: dict[str, Path], wall_s: float | None) -> None:
    episodes = {m: _records(d / "episodes.jsonl") for m, d in run_dirs.items()}
    evals = {m: _records(d / "eval.jsonl") for m, d in run_dirs.items()}
    scales = track_scales([r for rs in episodes.values() for r in rs])
    fig, (train_ax, eval_ax) = plt.subplots(1, 2, figsize=(11, 4))
    summary = []
    for method, records in episodes.items():
        track = records[0]["track"]
        steps = np.array([r["env_steps"] for r in records])
        perf = np.array([normalised_performance(r["mean_reward"], track, scales) for r in records])
        smooth = _moving_average(perf, args.window)
        reached = float(smooth.max())
        first = int(np.argmax(smooth >= 0.9 * reached))
        steps_to_90 = int(steps[first + min(args.window, len(perf)) - 1])
        train_ax.plot(steps[len(perf) - len(smooth) :], smooth, label=method)
        for test in sorted({e["track"] for e in evals[method]}):
            rows = [e for e in evals[method] if e["track"] == test]
            eval_ax.plot(
                [e["env_steps"] for e in rows],
                [e["mean_reward"] for e in rows],
                marker="o",
                label=f"{method} on {test}",
            )
        last_eval = {e["track"]: round(e["mean_reward"], 2) for e in evals[method][-3:]}
        print(
            f"{method}: normalised training performance on {track} reached {reached:.2f} "
            f"({args.window}-episode average), 90% of it after {steps_to_90} env steps; "
            f"{len(records)} episodes; last evaluation (mean reward/step) {last_eval}"
        )
        summary.append(f"{method}={reached:.2f}@{steps_to_90}")
    train_ax.set(xlabel="env steps", ylabel="normalised performance (track1)", title="training")
    eval_ax.set(
        xlabel="env steps", ylabel="mean reward per step", title="test tracks (best params)"
    )
    for max_speed, style in ((20.0, ":"), (30.0, "--")):
        mean_reward, length = _scripted_reference(track, max_speed)
        perf = normalised_performance(mean_reward, track, scales)
        train_ax.axhline(
            perf, color="grey", linestyle=style, label=f"scripted, {max_speed:.0f} m/s"
        )
        print(
            f"reference: scripted lane keeper capped at {max_speed:.0f} m/s on {track}: "
            f"{mean_reward:.2f} reward/step over a {length}-step episode "
            f"(normalised {perf:.2f} on this run's scale)"
        )
    train_ax.legend(fontsize=7)
    eval_ax.legend(fontsize=7)
    fig.tight_layout()
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=110)
    reached_steps = {m: rs[-1]["env_steps"] for m, rs in episodes.items()}
    wall = f"wall time {wall_s / 60:.1f} min" if wall_s is not None else "analysed after the fact"
    print(f"figure: {args.figure}; {wall}; env steps reached {reached_steps}")
    print(" ".join(summary))


if __name__ == "__main__":
    main()
