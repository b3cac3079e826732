"""Steps per second of one TorcsEnv in ``rollout`` against the raw bridge and TorchRL's own cost.

    PYTHONPATH=. python bench/torcs_throughput.py [--steps 5000] [--track g-track-1] [--pin-cpu 0]

Measured in one run, each the median of ``--repeats`` timings:
- ``torcs``: ``TorcsEnv.rollout`` with the scripted lane-keeping policy; time spent in resets is
  taken out (resets are reported on their own line);
- ``raw``: the same bridge round trips (same socket, parser and process) without EnvBase;
- ``noop_envbase``: an ``EnvBase`` with TorcsEnv's specs whose step does nothing but hand out a
  fresh copy of a zero tensordict, rolled out with the same policy.
Also: two TorcsEnv workers in a ``ParallelEnv`` and in a ``SerialEnv`` (total steps/s), and the
time per reset (the next race in the same TORCS process, and a fresh TORCS launch).
Last line: ``torcs=N raw=M noop_envbase=K``.
Timings on a shared 2-core VM are noisy; compare figures from the same run.
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import time

import torch
from tensordict import TensorDict
from torchrl.envs import EnvBase, ParallelEnv, SerialEnv

from torchrl_srl.envs.actions import ACTION_TABLE
from torchrl_srl.envs.torcs import TorcsEnv, protocol
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy


class NoopEnv(EnvBase):
    """Does nothing, with TorcsEnv's specs: the per-step cost of EnvBase and rollout alone."""

    def __init__(self, template: TorcsEnv) -> None:
        super().__init__(batch_size=template.batch_size)
        self.observation_spec = template.observation_spec.clone()
        self.action_spec = template.action_spec.clone()
        self.reward_spec = template.reward_spec.clone()
        self.done_spec = template.done_spec.clone()
        self._zero = self.full_observation_spec.zero().update(self.full_done_spec.zero())
        self._zero_next = self._zero.clone().update(self.full_reward_spec.zero())

    def _reset(self, tensordict=None, **kwargs) -> TensorDict:
        return self._zero.clone()

    def _step(self, tensordict: TensorDict) -> TensorDict:
        return self._zero_next.clone()

    def _set_seed(self, seed) -> None:
        pass


def timed(fn, repeats: int) -> float:
    """Median seconds of ``fn()`` over ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def raw_round_trips(env: TorcsEnv, steps: int, policy: LaneKeepingPolicy) -> None:
    """The bridge exchange TorcsEnv does per step, without EnvBase: act, receive, parse."""
    link = env._link
    obs = link.begin(link.episode + 1)
    for _ in range(steps):
        values = obs.values
        action = policy.choose(
            values[protocol.F_ANGLE], values[protocol.F_TRACK_POS], values[protocol.F_SPEED_MPS]
        )
        steer, accel_brake = ACTION_TABLE[action]
        obs = link.act(steer, max(accel_brake, 0.0), max(-accel_brake, 0.0))
        if not isinstance(obs, protocol.Observation):
            raise RuntimeError(f"raw loop fault: {obs}")


class CallTimer:
    """Replaces ``owner.<name>`` by a wrapper that adds up the seconds spent in it."""

    def __init__(self, owner, name: str) -> None:
        self.inner = getattr(owner, name)
        self.seconds, self.count = 0.0, 0
        setattr(owner, name, self)

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.count += 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--track", default="g-track-1")
    parser.add_argument("--frame-skip", type=int, default=None, help="default: the env's")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--resets", type=int, default=10)
    parser.add_argument(
        "--pin-cpu",
        type=int,
        default=None,
        help="pin this process and its TORCS to one CPU (lockstep: no cross-CPU wake-ups); "
        "the two-worker figures are then skipped",
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    kwargs = {"track": args.track}
    if args.frame_skip is not None:
        kwargs["frame_skip"] = args.frame_skip
    if args.pin_cpu is not None:
        os.sched_setaffinity(0, {args.pin_cpu})
        kwargs["torcs_cpus"] = (args.pin_cpu,)
    policy = LaneKeepingPolicy()

    env = TorcsEnv(**kwargs)
    noop = NoopEnv(env)
    resets, steps, acts = (
        CallTimer(env, "_reset"),
        CallTimer(env, "_step"),
        CallTimer(env._link, "act"),
    )
    noop.rollout(100, policy)
    env.rollout(100, policy, break_when_any_done=False)  # warm-up
    # Interleaved, so that the VM's slow and fast phases hit all three alike.
    noop_times, raw_times, torcs_times, own_times = [], [], [], []
    for _ in range(args.repeats):
        noop_times.append(
            timed(lambda: noop.rollout(args.steps, policy, break_when_any_done=False), 1)
        )
        raw_times.append(timed(lambda: raw_round_trips(env, args.steps, policy), 1))
        resets.seconds = steps.seconds = acts.seconds = 0.0
        start = time.perf_counter()
        env.rollout(args.steps, policy, break_when_any_done=False)
        torcs_times.append(time.perf_counter() - start - resets.seconds)
        own_times.append((steps.seconds - acts.seconds) / args.steps)
    noop_s, raw_s, torcs_s = map(statistics.median, (noop_times, raw_times, torcs_times))
    print(f"resets during the rollouts: {resets.count}, faults: {env.faults}")
    own_us = statistics.median(own_times) * 1e6
    print(f"TorcsEnv._step's own work (outside the bridge round trip): {own_us:.0f} us/step")

    next_race_s = timed(env.reset, args.resets)
    env.close()
    relaunch_env = TorcsEnv(**kwargs, races_per_process=1)
    relaunch_s = timed(relaunch_env.reset, args.resets)
    relaunch_env.close()
    print(f"reset: next race {next_race_s * 1e3:.1f} ms, fresh TORCS {relaunch_s * 1e3:.1f} ms")

    for batched_cls in (ParallelEnv, SerialEnv) if args.pin_cpu is None else ():
        workers = batched_cls(2, functools.partial(TorcsEnv, **kwargs))
        workers.rollout(100, policy, break_when_any_done=False)
        batched_s = timed(
            lambda workers=workers: workers.rollout(args.steps, policy, break_when_any_done=False),
            args.repeats,
        )
        workers.close()
        print(
            f"2 workers ({batched_cls.__name__}): {2 * args.steps / batched_s:.0f} steps/s in total"
        )

    torcs, raw, noop_rate = (round(args.steps / s) for s in (torcs_s, raw_s, noop_s))
    print(f"torcs={torcs} raw={raw} noop_envbase={noop_rate}")


if __name__ == "__main__":
    main()
