"""Whole-episode chunks from one car: what the training loop's TorchRL ``Collector`` yields, for less.

The loop asks TorchRL's ``Collector`` for one complete episode at a time (``frames_per_batch=1``
to poll every step, ``trajs_per_batch=1``, ``traj_format="cat"``), with uniform random actions
for the first ``init_random_frames`` steps. Per env step its machinery (the one-step rollout
call, the carrier updates, the trajectory pool, ``_traj_ingest`` and the final ``torch.cat``)
cost more than the stand-in's own step. :class:`EpisodeCollector` runs the same steps in one
loop: the same resets, policy calls and random actions (so the same draws from the global RNG
and the env's generators, the set-up's policy probe included), ``env.step_and_maybe_reset``
(the env's fast ``step_mdp`` where it has one, :mod:`torchrl_srl.envs.fastpath`), each step
copied into preallocated tensors as it comes. A chunk holds the entries the ``Collector``'s does
(``("collector", "traj_ids")`` included) with the same values; ``tests/training/
test_collection.py`` compares the two chunk by chunk, and a fixed-seed run's records.

One car only: ``env.batch_size`` ``(1,)`` (the stand-in's one car) or ``()`` (one
``TorcsEnv``). Several cars end episodes at different steps, which TorchRL's trajectory assembly
handles; :func:`make_collector` picks the ``Collector`` there.
"""

from __future__ import annotations

from collections.abc import Iterator

import torch
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_srl.envs.fastpath import _Recording

_TRAJ_IDS = ("collector", "traj_ids")
#: The batch sizes of one car's env: the stand-in's ``(1,)``, a ``TorcsEnv``'s ``()``.
ONE_CAR = ((1,), ())
#: Steps a chunk's recording may grow to (it allocates as it goes, doubling).
_MAX_EPISODE_STEPS = 10**9


class EpisodeCollector:
    """Yields one complete episode of one car per iteration, as a flat (time) tensordict.

    Args:
        env: an env of batch size ``(1,)`` or ``()``.
        policy: a TensorDict module writing ``"action"`` (and whatever else it writes).
        init_random_frames: env steps, from the start, that take ``env.rand_action`` instead.

    Runs without gradient and with ``ExplorationType.RANDOM``, as TorchRL's collector does.
    :meth:`shutdown` closes the env.
    """

    def __init__(self, env: EnvBase, policy, *, init_random_frames: int = 0) -> None:
        if tuple(env.batch_size) not in ONE_CAR:
            raise ValueError(
                f"EpisodeCollector drives one car: env.batch_size must be (1,) or (), got "
                f"{tuple(env.batch_size)}"
            )
        self.env, self.policy = env, policy
        self.init_random_frames = int(init_random_frames)
        self.frames = 0
        self._next_traj = 0
        with torch.no_grad():
            self._carrier = env.reset()
        self._carrier.set(_TRAJ_IDS, self._traj_ids())
        # TorchRL's Collector calls the policy once at set-up to learn its output keys; the
        # same call makes the same draws (epsilon-greedy), so both loops go on alike.
        with torch.no_grad():
            probe = self.policy(self._carrier.copy())
        # Every step then holds the policy's outputs (zeros until the policy first acts, as in
        # TorchRL's preallocated rollout), so that the steps of a chunk stack.
        for key in probe.keys(True, True):
            if key not in self._carrier.keys(True, True):
                self._carrier.set(key, torch.zeros_like(probe.get(key)))

    def _traj_ids(self) -> torch.Tensor:
        ids = torch.full(tuple(self.env.batch_size), self._next_traj, dtype=torch.int64)
        self._next_traj += 1
        return ids.to(self._carrier.device) if self._carrier.device is not None else ids

    def __iter__(self) -> Iterator[TensorDictBase]:
        env, policy = self.env, self.policy
        while True:
            recording = _Recording(_MAX_EPISODE_STEPS, len(env.batch_size))
            carrier = self._carrier
            with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
                while True:
                    if self.frames < self.init_random_frames:
                        env.rand_action(carrier)
                    else:
                        out = policy(carrier)
                        if out is not carrier:
                            carrier.update(out)
                    stepped, carrier = env.step_and_maybe_reset(carrier)
                    recording.add(stepped)
                    self.frames += 1
                    if stepped.get(("next", "done")).any():
                        carrier.set(_TRAJ_IDS, self._traj_ids())
                        break
                    carrier.set(_TRAJ_IDS, stepped.get(_TRAJ_IDS))
            self._carrier = carrier
            yield recording.result(True).reshape(-1)

    def shutdown(self) -> None:
        if not self.env.is_closed:
            self.env.close()


def make_collector(
    env: EnvBase, policy, *, init_random_frames: int, device, torchrl_fast_paths: bool = True
) -> object:
    """The training loop's collector of whole episodes: :class:`EpisodeCollector` for one car,
    :func:`torchrl_collector` for several, or always (``torchrl_fast_paths=False``)."""
    if torchrl_fast_paths and tuple(env.batch_size) in ONE_CAR:
        return EpisodeCollector(env, policy, init_random_frames=init_random_frames)
    return torchrl_collector(env, policy, init_random_frames=init_random_frames, device=device)


def torchrl_collector(env: EnvBase, policy, *, init_random_frames: int, device) -> Collector:
    """TorchRL's ``Collector`` yielding one complete episode per car per chunk (what
    :class:`EpisodeCollector` reproduces for one car)."""
    return Collector(
        env,
        policy,
        frames_per_batch=env.batch_size.numel(),  # polling granularity; chunks are whole episodes
        total_frames=-1,
        trajs_per_batch=env.batch_size.numel(),
        traj_format="cat",
        init_random_frames=init_random_frames,
        auto_register_policy_transforms=False,
        # Env, policy and chunks on the run's device: the collector then acts with the model
        # itself rather than a copy of it cast to another device, which the updates would miss.
        device=device,
    )
