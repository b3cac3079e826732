"""Steps per second of one TorcsEnv(pixels=True), and the time from reset to the first observation.

    PYTHONPATH=. python bench/torcs_pixels.py [--steps 2000] [--resets 5] [--track g-track-1]
        [--full-view-render-threads 0]

Measured in one run:
- ``pixels``: TorcsEnv(pixels=True) (GUI TORCS on its own Xvfb, the bridge renders and reads a
  64x64 frame per step) stepped by the scripted lane-keeping policy, resets taken out;
- ``full_view``: the same with ``view_distance_factor=2.0`` (Debian's own "fov factor": the camera
  sees 1200 m instead of 300 m), stepped in alternating blocks with ``pixels`` so that both see the
  same load on a shared machine; ``--full-view-render-threads 2`` gives it llvmpipe's own thread
  count too, i.e. the settings before view_distance_factor and render_threads existed;
- ``console``: the same loop with console TorcsEnv (no rendering), the baseline;
- where the time goes: CPU milliseconds per step of torcs-bin (all its threads: simulation and
  software-GL rendering; in console mode the simulation alone) and of this Python process, from
  /proc;
- ``reset``: reset() to its first observation with pixels when the next race of TORCS's event
  starts it (the usual case: a results screen and the car reloaded), the median of ``--resets``;
  ``launch``: the same when a fresh GUI TORCS has to be started (its menus walked and the track
  loaded: the first reset, after a fault, and every ``races_per_process`` episodes).
Last line: ``pixels=N full_view=F console=M ratio=R reset_s=S launch_s=L`` (ratio: pixels over
console). Timings on a shared 2-core VM are noisy; compare figures from the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass

import torch

from torchrl_srl.envs.torcs import TorcsEnv
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy

TICKS = os.sysconf("SC_CLK_TCK")
BLOCK = 250  # steps per turn when two envs alternate


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (all its threads)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


@dataclass
class Meter:
    """One env, its policy and its last observation; wall and CPU time of its steps so far."""

    env: TorcsEnv
    td: object = None
    steps: int = 0
    elapsed: float = 0.0
    torcs_cpu: float = 0.0
    torcs_steps: int = 0  # steps whose torcs-bin CPU was measured (not cut by a relaunch)
    own_cpu: float = 0.0

    def __post_init__(self) -> None:
        self.policy = LaneKeepingPolicy()
        self.td = self.env.reset()

    def run(self, steps: int) -> None:
        """``steps`` more steps; episode ends reset the env outside the timing."""
        done = 0
        while done < steps:
            pid = self.env.torcs_pid
            torcs_before, own_before = cpu_s(pid), time.process_time()
            start = time.perf_counter()
            n = 0
            while done + n < steps:
                self.td = self.env.step(self.policy(self.td))["next"]
                n += 1
                if self.td["done"].item():
                    break
            self.elapsed += time.perf_counter() - start
            self.own_cpu += time.process_time() - own_before
            if self.env.torcs_pid == pid:
                self.torcs_cpu += cpu_s(pid) - torcs_before
                self.torcs_steps += n
            done += n
            if self.td["done"].item():
                self.td = self.env.reset()
        self.steps += steps

    def figures(self) -> tuple[float, float, float]:
        """(steps/s, torcs-bin CPU ms/step, own CPU ms/step)."""
        return (
            self.steps / self.elapsed,
            1e3 * self.torcs_cpu / max(self.torcs_steps, 1),
            1e3 * self.own_cpu / self.steps,
        )


def median_reset_s(env: TorcsEnv, resets: int) -> tuple[float, float, float]:
    """(median, min, max) seconds from reset() to its first observation."""
    times = []
    for _ in range(resets):
        start = time.perf_counter()
        env.reset()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), max(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--resets", type=int, default=5)
    parser.add_argument("--track", default="g-track-1")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument(
        "--full-view-render-threads", type=int, default=0, help="render_threads of full_view"
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    pixels_env = TorcsEnv(args.track, pixels=True)
    full_env = TorcsEnv(
        args.track,
        pixels=True,
        view_distance_factor=2.0,
        render_threads=args.full_view_render_threads,
    )
    try:
        pixels, full = Meter(pixels_env), Meter(full_env)
        while pixels.steps < args.steps:
            block = min(BLOCK, args.steps - pixels.steps)
            pixels.run(block)
            full.run(block)
        reset = median_reset_s(pixels_env, args.resets)
        faults = pixels_env.faults + full_env.faults
    finally:
        pixels_env.close()
        full_env.close()
    launch_env = TorcsEnv(args.track, pixels=True, races_per_process=1)
    try:
        launch = median_reset_s(launch_env, args.resets)
    finally:
        launch_env.close()
    console_env = TorcsEnv(args.track)
    try:
        console = Meter(console_env)
        console.run(args.steps)
    finally:
        console_env.close()

    px, px_torcs, px_own = pixels.figures()
    fv, fv_torcs, fv_own = full.figures()
    co, co_torcs, _ = console.figures()
    print(
        f"track {args.track}, frame_skip {pixels_env.frame_skip}, {args.steps} steps, faults {faults}"
    )
    print(
        f"pixels: {px:.0f} steps/s; per step torcs-bin CPU {px_torcs:.2f} ms (simulation + "
        f"rendering), python CPU {px_own:.2f} ms"
    )
    print(
        f"full view (view_distance_factor 2.0, render_threads {args.full_view_render_threads}): "
        f"{fv:.0f} steps/s; per step torcs-bin CPU "
        f"{fv_torcs:.2f} ms, python CPU {fv_own:.2f} ms"
    )
    print(
        f"console (no rendering): {co:.0f} steps/s; per step torcs-bin CPU {co_torcs:.2f} ms "
        "(simulation alone)"
    )
    for name, (med, lo, hi) in (("next race", reset), ("fresh GUI TORCS", launch)):
        print(
            f"reset to first observation with pixels, {name}: median {med:.2f} s "
            f"(min {lo:.2f}, max {hi:.2f}, {args.resets} resets)"
        )
    print(
        f"pixels={px:.0f} full_view={fv:.0f} console={co:.0f} ratio={px / co:.3f} "
        f"reset_s={reset[0]:.2f} launch_s={launch[0]:.2f}"
    )


if __name__ == "__main__":
    main()
