"""Throughput of the procedural stand-in against gymnasium's CarRacing-v3, measured in one run.

Prints car-steps/s of ``ProceduralRacingEnv`` for B = 1, 16, 64, 256 cars with and without pixels
(random actions, ``step_and_maybe_reset`` so finished cars restart as in training), where one
step's time goes at B=64 with pixels, then the ratio of B=64 with pixels to CarRacing-v3 (single
process, random actions; it renders its 96x96 observation every step) from ``--ratio-pairs``
pairs of short runs of the two, one right after the other (the order alternating), so that both
sides of a pair meet the same phase of the VM, whose speed drifts by up to ~1.5x within seconds.
The last line is the issue's target figure, the median of the pairs' ratios:
``procedural_b64_pixels/carracing=R`` (goal: R >= 150).

Run: ``PYTHONPATH=. python bench/procedural_throughput.py`` (``--help`` for options). Rates are
per second of this process's CPU time by default (``--clock wall`` for wall time), so that the
figures hold on a machine shared with other jobs, as the project's 2-core VMs are. CarRacing
needs ``gymnasium[box2d]`` (the ``bench`` extra); the script installs it with pip when it is
missing, or says that it cannot.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

import torch

from torchrl_srl.envs.procedural import ProceduralRacingEnv, dynamics


@dataclass(frozen=True)
class Timing:
    """How each figure is timed: the best of ``repeats`` runs of ~``seconds`` on ``clock``.

    ``clock="cpu"`` counts this process's CPU time, ``"wall"`` wall time. On a quiet machine the
    two agree (one thread); on a shared one, CPU time leaves out the time other jobs hold the
    core, which wall time charges to whichever side of the ratio it happens to hit. The best
    repeat, not the mean, for the same reason.
    """

    seconds: float
    repeats: int
    clock: str


CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


def best_rate(run, count: int, timing: Timing) -> float:
    """Best rate (``count`` per second) of ``run()`` over the repeats of ``timing``."""
    clock = CLOCKS[timing.clock]
    run()  # warm up
    best = 0.0
    for _ in range(timing.repeats):
        n, start = 0, clock()
        while clock() - start < timing.seconds:
            run()
            n += 1
        best = max(best, n * count / (clock() - start))
    return best


def procedural_stepper(batch: int, pixels: bool):
    """One ``step_and_maybe_reset`` of B cars with random actions per call."""
    env = ProceduralRacingEnv("track1", batch_size=batch, pixels=pixels)
    env.set_seed(0)
    generator = torch.Generator().manual_seed(0)
    actions = torch.randint(0, 6, (256, batch), generator=generator)
    state = {"td": env.reset(), "i": 0}

    def run() -> None:
        td = state["td"]
        td.set("action", actions[state["i"] % len(actions)])
        _, state["td"] = env.step_and_maybe_reset(td)
        state["i"] += 1

    return run


def procedural_rate(batch: int, pixels: bool, timing: Timing) -> float:
    return best_rate(procedural_stepper(batch, pixels), batch, timing)


def breakdown(batch: int, timing: Timing) -> list[tuple[str, float]]:
    """Milliseconds per env step at ``batch`` cars with pixels, by part.

    The parts of ``env.step`` are timed alone (best of ``timing``) at the state of cars that
    have driven a while; a loop of ``step_and_maybe_reset`` as in :func:`procedural_rate` then
    splits the whole step into ``env.step``, TorchRL's ``step_mdp`` and the reset of the
    finished cars (averaged over all steps, most of which reset no car).
    """
    env = ProceduralRacingEnv("track1", batch_size=batch, pixels=True)
    td = env.reset()
    td.set("action", torch.full((batch,), 4))
    for _ in range(20):  # get the cars moving
        td = env.step(td)["next"].set("action", torch.full((batch,), 4))
    car, track = env._car, env.track
    action = torch.full((batch,), 4)
    on_road = torch.ones(batch, dtype=torch.bool)
    index = track.project(car.x, car.y, env._index)[0]
    parts = {
        "dynamics": lambda: dynamics.integrate(
            car,
            dynamics.select_inputs(env._control_inputs, action, on_road),
            env.car_params,
            env.dt_s,
        ),
        "projection onto the track": lambda: track.project(car.x, car.y, env._index),
        "range finders": lambda: env.range_finders(car.x, car.y, car.heading, index, on_road),
        "camera": lambda: env.camera.render(car.x, car.y, car.heading, index),
        "whole env.step": lambda: env.step(td.clone(False)),
    }
    times = [(name, 1e3 / best_rate(fn, 1, timing)) for name, fn in parts.items()]
    accounted = sum(t for name, t in times[:-1])
    times.insert(-1, ("rest (reward, rules, TensorDict, EnvBase)", times[-1][1] - accounted))

    env.set_seed(0)
    generator = torch.Generator().manual_seed(0)
    actions = torch.randint(0, 6, (256, batch), generator=generator)
    clock = CLOCKS[timing.clock]
    spent = {"env.step": 0.0, "step_mdp": 0.0, "reset of finished cars": 0.0}
    td, steps, resets = env.reset(), 0, 0
    start = clock()
    while clock() - start < timing.seconds * timing.repeats or steps < 50:
        td.set("action", actions[steps % len(actions)])
        t0 = clock()
        td = env.step(td)
        t1 = clock()
        td = env._step_mdp(td)
        t2 = clock()
        resets += int(td["done"].sum())
        td = env.maybe_reset(td)
        t3 = clock()
        spent["env.step"] += t1 - t0
        spent["step_mdp"] += t2 - t1
        spent["reset of finished cars"] += t3 - t2
        steps += 1
    times.append(("-- in a step_and_maybe_reset loop:", float("nan")))
    times += [(f"  {name}", 1e3 * t / steps) for name, t in spent.items()]
    times.append((f"  (cars reset per step: {resets / steps:.2f})", float("nan")))
    return times


def ensure_box2d(install: bool) -> str | None:
    """None when CarRacing can run, else the reason it cannot."""
    try:
        importlib.import_module("Box2D")
        return None
    except ImportError:
        pass
    if not install:
        return "Box2D is not installed (pip install 'gymnasium[box2d]', or run with --install)"
    print("installing gymnasium[box2d] for the CarRacing-v3 baseline ...", flush=True)
    result = subprocess.run(
        [sys.executable, "-m", "pip", "install", "gymnasium[box2d]"],
        capture_output=True,
        text=True,
    )
    if result.returncode != 0:
        return f"pip install 'gymnasium[box2d]' failed: {result.stderr.strip()[-300:]}"
    importlib.invalidate_caches()
    try:
        importlib.import_module("Box2D")
    except ImportError as err:
        return f"Box2D still not importable after installing: {err}"
    return None


def carracing_stepper():
    """One CarRacing-v3 step with a random action per call (resetting at the episode's end),
    and a function that closes the env."""
    import gymnasium

    env = gymnasium.make("CarRacing-v3")
    env.reset(seed=0)
    env.action_space.seed(0)

    def run() -> None:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()

    return run, env.close


def rate_for(run, count: int, seconds: float, clock) -> float:
    """``count`` per second of ``run()`` called for ~``seconds`` of ``clock``."""
    n, start = 0, clock()
    while clock() - start < seconds:
        run()
        n += 1
    return n * count / (clock() - start)


def paired_ratio(pairs: int, seconds: float, clock_name: str) -> tuple[list[float], ...]:
    """Rates of B=64 with pixels and of CarRacing-v3 in ``pairs`` pairs of ~``seconds`` runs
    each, one right after the other (which goes first alternates), and each pair's ratio."""
    clock = CLOCKS[clock_name]
    ours_run = procedural_stepper(64, True)
    theirs_run, close = carracing_stepper()
    for run in (ours_run, theirs_run):  # warm up
        rate_for(run, 1, seconds / 2, clock)
    ours, theirs = [], []
    for pair in range(pairs):
        if pair % 2 == 0:
            ours.append(rate_for(ours_run, 64, seconds, clock))
            theirs.append(rate_for(theirs_run, 1, seconds, clock))
        else:
            theirs.append(rate_for(theirs_run, 1, seconds, clock))
            ours.append(rate_for(ours_run, 64, seconds, clock))
    close()
    return ours, theirs, [a / b for a, b in zip(ours, theirs, strict=True)]


def spread(values: list[float], fmt: str) -> str:
    """Median and the range of ``values``, formatted."""
    low, high = min(values), max(values)
    return f"{statistics.median(values):{fmt}} ({low:{fmt}}-{high:{fmt}})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="time by this process's CPU time (robust to other jobs) or by wall time",
    )
    parser.add_argument("--seconds", type=float, default=1.5, help="time per repeat")
    parser.add_argument("--repeats", type=int, default=3, help="repeats per figure (best kept)")
    parser.add_argument(
        "--batch-sizes", type=int, nargs="+", default=[1, 16, 64, 256], help="cars per env"
    )
    parser.add_argument(
        "--ratio-pairs",
        type=int,
        default=30,
        help="pairs of B=64-with-pixels and CarRacing-v3 runs, one after the other, for the ratio",
    )
    parser.add_argument(
        "--pair-seconds", type=float, default=0.5, help="time of each side of a pair"
    )
    parser.add_argument(
        "--ratio-only",
        action="store_true",
        help="only the ratio to CarRacing-v3 (no table of batch sizes, no breakdown)",
    )
    parser.add_argument(
        "--no-install",
        dest="install",
        action="store_false",
        help="do not pip-install gymnasium[box2d] when it is missing",
    )
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads must be >= 1, got {args.threads}")
    if args.ratio_pairs < 1:
        parser.error(f"--ratio-pairs must be >= 1, got {args.ratio_pairs}")
    if not args.pair_seconds > 0:
        parser.error(f"--pair-seconds must be > 0, got {args.pair_seconds}")
    torch.set_num_threads(args.threads)
    timing = Timing(args.seconds, args.repeats, args.clock)
    print(
        f"torch {torch.__version__}, {args.threads} thread(s); best of {args.repeats} x "
        f"{args.seconds} s of {args.clock} time per figure"
    )

    if not args.ratio_only:
        rates: dict[tuple[int, bool], float] = {}
        print("\nProceduralRacingEnv('track1'), car-steps/s:")
        print(f"{'B':>5} {'no pixels':>12} {'pixels':>12}")
        for batch in args.batch_sizes:
            for pixels in (False, True):
                rates[batch, pixels] = procedural_rate(batch, pixels, timing)
            print(f"{batch:>5} {rates[batch, False]:>12,.0f} {rates[batch, True]:>12,.0f}")

        print("\nWhere one env step goes (B=64, pixels), ms:")
        for name, ms in breakdown(64, Timing(args.seconds / 3, args.repeats, args.clock)):
            print(f"  {name:<42} {ms:7.3f}" if ms == ms else f"  {name}")

    reason = ensure_box2d(args.install)
    if reason is not None:
        print(f"\nCarRacing-v3 baseline unavailable: {reason}")
        print("procedural_b64_pixels/carracing=unavailable")
        return
    # The ratio from pairs of short runs of the two, one right after the other, so that both
    # sides of each pair meet the same phase of the shared VM (whose speed drifts ~1.5x within
    # seconds); both are one thread, timed on the same clock.
    print(
        f"\nB=64 with pixels against CarRacing-v3 (gymnasium, 1 process, random actions), "
        f"{args.ratio_pairs} pairs of {args.pair_seconds} s each, median (range):"
    )
    ours, theirs, ratios = paired_ratio(args.ratio_pairs, args.pair_seconds, args.clock)
    print(f"  procedural B=64 with pixels: {spread(ours, ',.0f')} car-steps/s")
    print(f"  CarRacing-v3:                {spread(theirs, ',.0f')} steps/s")
    quartiles = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else ratios * 3
    print(f"  ratio: {spread(ratios, '.1f')}, quartiles {quartiles[0]:.1f} / {quartiles[2]:.1f}")
    print(f"procedural_b64_pixels/carracing={statistics.median(ratios):.1f}")


if __name__ == "__main__":
    main()
