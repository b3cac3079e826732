"""Steps per second of one TorcsEnv(pixels=True), and the time from reset to the first observation.

    PYTHONPATH=. python bench/torcs_pixels.py [--steps 2000] [--resets 5] [--track g-track-1]

Measured in one run:
- ``pixels``: TorcsEnv(pixels=True) (GUI TORCS on its own Xvfb, the bridge renders and reads a
  64x64 frame per step) stepped by the scripted lane-keeping policy, resets taken out;
- ``console``: the same loop with console TorcsEnv (no rendering), the baseline;
- where the time goes: CPU seconds per step of torcs-bin (with pixels simulation + software-GL
  rendering, in console mode the simulation alone) and of this Python process, from /proc;
- ``reset``: reset() to its first observation with pixels (each reset launches GUI TORCS, walks
  its menus and loads the track), the median of ``--resets``.
Last line: ``pixels=N console=M ratio=R reset_s=S``.
Timings on a shared 2-core VM are noisy; compare figures from the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import torch

from torchrl_srl.envs.torcs import TorcsEnv
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid``."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def run_steps(env: TorcsEnv, steps: int) -> tuple[float, float, float]:
    """(steps/s, torcs-bin CPU s/step, own CPU s/step) over ``steps`` steps; resets excluded."""
    policy = LaneKeepingPolicy()
    td = env.reset()
    done_steps, elapsed, torcs_cpu, own_cpu = 0, 0.0, 0.0, 0.0
    while done_steps < steps:
        pid = env.torcs_pid
        torcs_before, own_before = cpu_s(pid), time.process_time()
        start = time.perf_counter()
        n = 0
        while done_steps + n < steps:
            td = env.step(policy(td))["next"]
            n += 1
            if td["done"].item():
                break
        elapsed += time.perf_counter() - start
        own_cpu += time.process_time() - own_before
        if env.torcs_pid == pid:
            torcs_cpu += cpu_s(pid) - torcs_before
        done_steps += n
        if td["done"].item():
            td = env.reset()
    return steps / elapsed, torcs_cpu / steps, own_cpu / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--resets", type=int, default=5)
    parser.add_argument("--track", default="g-track-1")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    env = TorcsEnv(args.track, pixels=True)
    try:
        pixels, torcs_cpu, own_cpu = run_steps(env, args.steps)
        resets = []
        for _ in range(args.resets):
            start = time.perf_counter()
            env.reset()
            resets.append(time.perf_counter() - start)
        faults = env.faults
    finally:
        env.close()
    console_env = TorcsEnv(args.track)
    try:
        console, console_torcs_cpu, _ = run_steps(console_env, args.steps)
    finally:
        console_env.close()

    reset_s = statistics.median(resets)
    print(f"track {args.track}, frame_skip {env.frame_skip}, {args.steps} steps, faults {faults}")
    print(
        f"pixels: {pixels:.0f} steps/s; per step torcs-bin CPU {torcs_cpu * 1e3:.2f} ms "
        f"(simulation + rendering), python CPU {own_cpu * 1e3:.2f} ms"
    )
    print(
        f"console (no rendering): {console:.0f} steps/s; per step torcs-bin CPU "
        f"{console_torcs_cpu * 1e3:.2f} ms (simulation alone)"
    )
    print(
        f"reset to first observation with pixels: median {reset_s:.2f} s "
        f"(min {min(resets):.2f}, max {max(resets):.2f}, {len(resets)} resets)"
    )
    print(
        f"pixels={pixels:.0f} console={console:.0f} ratio={pixels / console:.3f} reset_s={reset_s:.2f}"
    )


if __name__ == "__main__":
    main()
