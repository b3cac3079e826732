"""Steps per second of one TorcsEnv in ``rollout`` against the raw bridge and TorchRL's own cost.

    PYTHONPATH=. python bench/torcs_throughput.py [--steps 5000] [--track g-track-1] [--pin-cpu 0]
        [--gc-freeze] [--breakdown]

Measured in one run, each the median of ``--repeats`` timings (interleaved):
- ``torcs``: ``TorcsEnv.rollout`` with the scripted lane-keeping policy; time spent in resets is
  taken out (resets are reported on their own line); ``torcs_torchrl_loop`` is the same through
  TorchRL's own ``EnvBase.rollout`` loop (which keeps every step's tensordict until it stacks
  them: see ``torchrl_srl.envs.fastpath``), printed on its own line;
- ``raw``: the same bridge round trips (same socket, parser and process) without EnvBase;
- ``noop_envbase``: an ``EnvBase`` with TorcsEnv's specs whose step does nothing but hand out new
  tensordicts of zeros (no tensor made), through TorchRL's own step machinery, rolled out with
  the same policy; ``noop_fast`` is the same env with the per-step fast paths TorcsEnv uses
  (``torchrl_srl.envs.fastpath.CompleteStepMixin``), printed on its own line.
Each also gets its CPU time per step: this process's (``time.process_time``) and, for the lines
that drive TORCS, TORCS's (``/proc/<pid>/stat``), with the rate that CPU time alone allows: in strict
lockstep nothing overlaps, so on an idle machine the wall time per step approaches their sum
(plus the loopback wake-ups), while on a loaded one the wall figures also hold other processes'
time slices.
``--breakdown`` adds where a step's wall time goes, part by part (timed after the lines above:
its timers add their own cost, so the main figures are of the plain loop users run).
Also: two TorcsEnv workers in a ``ParallelEnv`` and in a ``SerialEnv`` (total steps/s), and the
time per reset (the next race in the same TORCS process, and a fresh TORCS launch).
Last line: ``torcs=N raw=M noop_envbase=K`` (wall-clock steps/s).
Timings on a shared 2-core VM are noisy; compare figures from the same run.
"""

from __future__ import annotations

import argparse
import functools
import gc
import os
import statistics
import time

import torch
from tensordict import TensorDict
from torchrl.envs import EnvBase, ParallelEnv, SerialEnv

from torchrl_srl.envs.actions import ACTION_TABLE
from torchrl_srl.envs.fastpath import CompleteStepMixin, _Recording
from torchrl_srl.envs.torcs import TorcsEnv, protocol
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy


class NoopEnv(EnvBase):
    """Does nothing, with TorcsEnv's specs: the per-step cost of EnvBase and rollout alone.

    Each step hands out new tensordicts of the specs' structure holding the same zero tensors (a
    shallow copy: the cheapest complete output, no tensor is made), through TorchRL's own step
    machinery (its completion pass and step_mdp)."""

    def __init__(self, template: TorcsEnv) -> None:
        super().__init__(batch_size=template.batch_size)
        self.observation_spec = template.observation_spec.clone()
        self.action_spec = template.action_spec.clone()
        self.reward_spec = template.reward_spec.clone()
        self.done_spec = template.done_spec.clone()
        self._zero = self.full_observation_spec.zero().update(self.full_done_spec.zero())
        self._zero_next = self._zero.clone().update(self.full_reward_spec.zero())

    def _reset(self, tensordict=None, **kwargs) -> TensorDict:
        return self._zero.copy()

    def _step(self, tensordict: TensorDict) -> TensorDict:
        return self._zero_next.copy()

    def _set_seed(self, seed) -> None:
        pass


class FastNoopEnv(CompleteStepMixin, NoopEnv):
    """NoopEnv with the per-step fast paths TorcsEnv uses (CompleteStepMixin): what is left of
    EnvBase's cost for an env built like TorcsEnv."""


def process_cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a process has used so far, from /proc."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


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
    """Replaces ``owner.<name>`` by a wrapper that adds up the seconds (wall and this process's
    CPU) spent in it."""

    def __init__(self, owner, name: str) -> None:
        self.inner = getattr(owner, name)
        self.seconds, self.cpu_seconds, self.count = 0.0, 0.0, 0
        setattr(owner, name, self)

    def __call__(self, *args, **kwargs):
        start, start_cpu = time.perf_counter(), time.process_time()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.cpu_seconds += time.process_time() - start_cpu
            self.count += 1


def step_breakdown(env: TorcsEnv, policy, steps: int, repeats: int) -> None:
    """Where a step's wall time goes: TorcsEnv.rollout's loop spelled out (policy, ``step``,
    ``step_mdp``, ``maybe_reset``, the recording's copy), each part's best and median over
    ``repeats`` loops of ``steps`` steps; ``env._step`` split into the bridge round trip
    (``link.act``, TORCS's simulation included) and its own work. The timers add their own cost
    (~1 us per clock reading), so the parts add up to more than a plain rollout's step."""
    clock = time.perf_counter
    inner, acts = CallTimer(env, "_step"), CallTimer(env._link, "act")

    parts = {}
    for _ in range(repeats):
        td = env.reset()
        recording = _Recording(steps, td.ndim)
        inner.seconds = acts.seconds = 0.0
        sums = dict.fromkeys(("policy", "step", "step_mdp", "maybe_reset", "record"), 0.0)
        for _ in range(steps):
            t0 = clock()
            td.update(policy(td))
            t1 = clock()
            stepped = env.step(td)
            t2 = clock()
            td = env._step_mdp(stepped)
            t3 = clock()
            td = env.maybe_reset(td)
            t4 = clock()
            recording.add(stepped)
            t5 = clock()
            sums["policy"] += t1 - t0
            sums["step"] += t2 - t1
            sums["step_mdp"] += t3 - t2
            sums["maybe_reset"] += t4 - t3
            sums["record"] += t5 - t4
        sums["step"] -= inner.seconds  # EnvBase.step's own part
        sums["_step own"] = inner.seconds - acts.seconds
        sums["link.act"] = acts.seconds
        for name, seconds in sums.items():
            parts.setdefault(name, []).append(seconds / steps)
    print(f"one step, best / median of {repeats} loops of {steps} steps (us):")
    for name, times in parts.items():
        label = {"step": "EnvBase.step around _step", "link.act": "link.act (TORCS included)"}
        print(
            f"  {label.get(name, name):27s} {min(times) * 1e6:6.1f} / "
            f"{statistics.median(times) * 1e6:6.1f}"
        )


class GcTimer:
    """Adds up the wall seconds the cyclic garbage collector runs (``gc.callbacks``)."""

    def __init__(self) -> None:
        self.seconds, self._start = 0.0, 0.0
        gc.callbacks.append(self)

    def __call__(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._start = time.perf_counter()
        else:
            self.seconds += time.perf_counter() - self._start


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
    parser.add_argument(
        "--gc-freeze",
        action="store_true",
        help="gc.freeze() once set up: the cyclic garbage collector then no longer walks the "
        "~340k objects of the imports (torch, torchrl, ...) in its full collections, which the "
        "per-step tensordicts TorchRL's rollout loop keeps trigger (the noop and "
        "torcs_torchrl_loop lines)",
    )
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="also time each part of a step (30 loops of 400 steps, best and median)",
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
    noop, fast_noop = NoopEnv(env), FastNoopEnv(env)
    resets = CallTimer(env, "_reset")  # called once per episode: its own cost is negligible
    for warm_up in (noop, fast_noop, env):
        warm_up.rollout(100, policy, break_when_any_done=False)
    print(f"objects tracked by the garbage collector: {len(gc.get_objects())}")
    if args.gc_freeze:
        gc.collect()
        gc.freeze()
    collector = GcTimer()

    def rollout(which):
        return lambda: which.rollout(args.steps, policy, break_when_any_done=False)

    runs = {
        "noop": rollout(noop),
        "noop_fast": rollout(fast_noop),
        "raw": lambda: raw_round_trips(env, args.steps, policy),
        "torcs": rollout(env),
        "torcs_torchrl_loop": lambda: EnvBase.rollout(
            env, args.steps, policy, break_when_any_done=False
        ),
    }
    wall = {name: [] for name in runs}
    cpu = {name: [] for name in runs}  # (this process, TORCS) CPU seconds per step
    gc_s = {name: [] for name in runs}
    # Interleaved, so that the VM's slow and fast phases hit all of them alike.
    for _ in range(args.repeats):
        for name, run in runs.items():
            resets.seconds = resets.cpu_seconds = 0.0
            collector.seconds = 0.0
            pid = env.torcs_pid
            torcs_cpu = process_cpu_s(pid) if pid is not None else 0.0
            start, start_cpu = time.perf_counter(), time.process_time()
            run()
            wall[name].append((time.perf_counter() - start - resets.seconds) / args.steps)
            own_cpu = (time.process_time() - start_cpu - resets.cpu_seconds) / args.steps
            # TORCS's CPU time only when the same process ran the whole time (no relaunch).
            same = pid is not None and env.torcs_pid == pid
            torcs_cpu = (process_cpu_s(pid) - torcs_cpu) / args.steps if same else float("nan")
            cpu[name].append((own_cpu, 0.0 if name.startswith("noop") else torcs_cpu))
            gc_s[name].append(collector.seconds / args.steps)
    print(f"resets during the rollouts: {resets.count}, faults: {env.faults}")
    for name in runs:
        own = statistics.median(c[0] for c in cpu[name]) * 1e6
        torcs_cpu = statistics.median(c[1] for c in cpu[name]) * 1e6
        print(
            f"{name:18s}: {statistics.median(wall[name]) * 1e6:6.1f} us/step wall "
            f"({statistics.median(gc_s[name]) * 1e6:5.1f} in the garbage collector), CPU "
            f"{own:6.1f} us this process + {torcs_cpu:5.1f} us TORCS "
            f"(CPU-bound rate {1e6 / (own + torcs_cpu):6.0f}/s)"
        )

    if args.breakdown:
        step_breakdown(env, policy, 400, 30)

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

    torcs, raw, noop_rate = (
        round(1 / statistics.median(wall[k])) for k in ("torcs", "raw", "noop")
    )
    print(f"torcs={torcs} raw={raw} noop_envbase={noop_rate}")


if __name__ == "__main__":
    main()
