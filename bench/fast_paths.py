"""Each fast path against its stock TorchRL piece (``torchrl_fast_paths``), in one process.

Per piece, the fast and the stock side run the same work in blocks that alternate between them
(order swapped every round), timed on CPU time, on the stand-in with track + car, one car:

- ``step``: ``env.step_and_maybe_reset`` with the same random actions (``CompleteStepMixin`` on
  and off: its ``step`` and ``step_mdp`` against EnvBase's);
- ``rollout``: an evaluation's ``env.rollout(--rollout-steps, break_when_any_done=False)`` of
  random actions (the recording loop against EnvBase's ``rollout``);
- ``collector``: whole episodes from ``EpisodeCollector`` and TorchRL's ``Collector``, acting
  epsilon-greedily (0.15) with an untrained model (both envs on their fast step);
- ``dqn``: an ``rl`` update's loss, forward and backward at batch 16 through ``SRLLoss``
  (``DoubleDQNLoss`` against ``DQNLoss(double_dqn=True)``);
- ``sample``: a batch of 16 from a full replay buffer of the default capacity (the direct
  sampler against ``TensorDictReplayBuffer.sample``).

Prints each side's median ms per unit (env step, or update) and ``<piece>_speedup=S``: the
median over rounds of stock time / fast time (S > 1: the fast path is faster).

Run: ``PYTHONPATH=. python bench/fast_paths.py`` (``--help`` for options).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import HardUpdate

from torchrl_srl.envs.fastpath import use_fast_paths
from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods import sampling
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import SRLLoss, make_dqn_loss, sum_losses
from torchrl_srl.training.collection import EpisodeCollector, torchrl_collector
from torchrl_srl.training.factory import make_exploration_policy

MODALITIES = ("track", "car")
SIDES = ("fast", "stock")


def interleaved(run: dict[str, Callable[[], int]], rounds: int) -> dict[str, list[float]]:
    """Per round, each side's ms per unit of one ``run[side]()`` (which returns its units)."""
    for side in SIDES:  # warm up
        run[side]()
    times: dict[str, list[float]] = {side: [] for side in SIDES}
    for round_ in range(rounds):
        for side in SIDES if round_ % 2 == 0 else SIDES[::-1]:
            start = time.process_time()
            units = run[side]()
            times[side].append(1e3 * (time.process_time() - start) / units)
    return times


def _env(track: str, fast: bool) -> ProceduralRacingEnv:
    env = use_fast_paths(ProceduralRacingEnv(track, batch_size=1, pixels=False), fast)
    env.set_seed(0)
    return env


def steps(args) -> dict[str, Callable[[], int]]:
    actions = torch.randint(0, 6, (256, 1), generator=torch.Generator().manual_seed(0))
    state = {side: [_env(args.track, side == "fast"), None, 0] for side in SIDES}

    def run(side: str) -> int:
        env, td, done = state[side]
        td = env.reset() if td is None else td
        for _ in range(args.block):
            td.set("action", actions[done % len(actions)])
            _, td = env.step_and_maybe_reset(td)
            done += 1
        state[side][1:] = [td, done]
        return args.block

    return {side: (lambda side=side: run(side)) for side in SIDES}


def rollouts(args) -> dict[str, Callable[[], int]]:
    envs = {side: _env(args.track, side == "fast") for side in SIDES}

    def run(side: str) -> int:
        envs[side].rollout(args.rollout_steps, break_when_any_done=False)
        return args.rollout_steps

    return {side: (lambda side=side: run(side)) for side in SIDES}


def collectors(args) -> dict[str, Callable[[], int]]:
    torch.manual_seed(0)
    envs = {side: _env(args.track, True) for side in SIDES}
    model = make_srl_model(MODALITIES)
    policy = make_exploration_policy(model.q_network, envs["fast"].action_spec, 0.15)
    chunks = {
        "fast": iter(EpisodeCollector(envs["fast"], policy)),
        "stock": iter(torchrl_collector(envs["stock"], policy, init_random_frames=0, device="cpu")),
    }

    def run(side: str) -> int:
        collected = 0
        while collected < args.block:
            collected += next(chunks[side]).numel()
        return collected

    return {side: (lambda side=side: run(side)) for side in SIDES}


def dqn_updates(args) -> dict[str, Callable[[], int]]:
    torch.manual_seed(0)
    model = make_srl_model(MODALITIES)
    losses = {}
    for side in SIDES:
        dqn = make_dqn_loss(model, torchrl_fast_paths=side == "fast")
        HardUpdate(dqn, value_network_update_interval=500)  # as the updater's, never stepped
        losses[side] = SRLLoss(model.transition_encoder, {}, rl_loss=dqn)
    batches = [random_transitions(16, MODALITIES, seed=seed) for seed in range(8)]

    def run(side: str) -> int:
        for batch in batches:
            model.zero_grad()
            sum_losses(losses[side](batch.clone())).backward()
        return len(batches)

    return {side: (lambda side=side: run(side)) for side in SIDES}


def samples(args) -> dict[str, Callable[[], int]]:
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(20_000))
    for seed in range(20):  # random_transitions makes at most 1000 at once
        replay.extend(random_transitions(1000, MODALITIES, seed=seed).exclude("index"))
    draws = {"fast": lambda: sampling.sample(replay, 16), "stock": lambda: replay.sample(16)}

    def run(side: str) -> int:
        for _ in range(args.block):
            draws[side]()
        return args.block

    return {side: (lambda side=side: run(side)) for side in SIDES}


PIECES = {
    "step": steps,
    "rollout": rollouts,
    "collector": collectors,
    "dqn": dqn_updates,
    "sample": samples,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pieces", nargs="+", choices=list(PIECES), default=list(PIECES))
    parser.add_argument("--track", default="track1")
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--block", type=int, default=400, help="env steps per block")
    parser.add_argument("--rollout-steps", type=int, default=2000, help="an evaluation's")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(
        f"{args.track}, one car, {'+'.join(MODALITIES)}, {args.rounds} rounds, "
        f"{args.threads} thread(s), CPU time"
    )
    for piece in args.pieces:
        times = interleaved(PIECES[piece](args), args.rounds)
        unit = {"dqn": "update", "sample": "batch"}.get(piece, "env step")
        medians = ", ".join(f"{s} {statistics.median(times[s]):.3f} ms" for s in SIDES)
        speedup = statistics.median(
            s / f for f, s in zip(times["fast"], times["stock"], strict=True)
        )
        print(f"  {piece}: per {unit} {medians}")
        print(f"{piece}_speedup={speedup:.3f}")


if __name__ == "__main__":
    main()
