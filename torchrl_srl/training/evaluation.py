"""The evaluation protocol (§IV, Fig. 3, appendix).

Every 10^4 env steps the parameters that gave the best training-episode performance so far are
run on each test track for 2000 env steps with epsilon = 0.05 and no learning; the figure is the
mean reward per step over those 2000 steps (episodes restart as they end). With a training-track
sample the same rollouts also give the representation diagnostics
(:mod:`torchrl_srl.diagnostics`): what the evaluated embedding knows about the true state.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Mapping

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_srl.diagnostics.representation import (
    KNN_NEIGHBOURS,
    NO_DIAGNOSTICS,
    RepresentationDiagnostics,
    diagnose_rollouts,
)
from torchrl_srl.envs.constants import STATE_KEY
from torchrl_srl.modules import SRLModel
from torchrl_srl.training.factory import make_exploration_policy


class BestParameters:
    """Keeps a copy of the model's parameters from the best training episode so far."""

    def __init__(self) -> None:
        self.best_mean_reward = float("-inf")
        self.state: dict | None = None

    def offer(self, model: SRLModel, mean_reward: float) -> bool:
        if mean_reward <= self.best_mean_reward:
            return False
        self.best_mean_reward = float(mean_reward)
        self.state = copy.deepcopy(model.state_dict())
        return True

    def state_dict(self) -> dict:
        return {"best_mean_reward": self.best_mean_reward, "state": self.state}

    def load_state_dict(self, state: Mapping) -> None:
        self.best_mean_reward = state["best_mean_reward"]
        self.state = state["state"]


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """``mean_reward``: test track -> mean reward per step; ``diagnostics``: the representation
    figures of the same rollouts (:data:`NO_DIAGNOSTICS` without a training-track sample)."""

    mean_reward: dict[str, float]
    diagnostics: RepresentationDiagnostics


class Evaluator:
    """Runs the best parameters on the test tracks.

    Args:
        model: the trained model (only its structure is used; parameters come from ``best``).
        make_env: track name -> a single-car env (built once per track and reused).
        tracks: test track names; steps: env steps per track; epsilon: exploration.
        training_sample: returns training-track observations with their ``"state"`` (e.g.
            :func:`~torchrl_srl.diagnostics.replay_sample`), called once per evaluation, after
            the evaluated parameters are loaded; None: no representation diagnostics.
        make_policy: model -> the policy to evaluate; default epsilon-greedy on its
            ``q_network`` (a SAC agent passes its deterministic actor, and no epsilon applies).
    """

    def __init__(
        self,
        model: SRLModel,
        make_env: Callable[[str], EnvBase],
        tracks: list[str],
        *,
        steps: int = 2000,
        epsilon: float = 0.05,
        training_sample: Callable[[], TensorDictBase] | None = None,
        make_policy: Callable[[nn.Module], TensorDictModuleBase] | None = None,
    ) -> None:
        if steps < 1:
            raise ValueError(f"eval steps must be >= 1, got {steps!r}")
        if training_sample is not None and steps <= KNN_NEIGHBOURS:
            raise ValueError(
                f"eval steps ({steps}) must exceed the diagnostics' KNN_NEIGHBOURS "
                f"({KNN_NEIGHBOURS}); turn the diagnostics off (eval.diagnostics_samples=0) or "
                "evaluate longer"
            )
        self.model = copy.deepcopy(model)
        self.envs = {track: make_env(track) for track in tracks}
        # The model's action spec is a CPU spec: moved to the envs' device, so that
        # epsilon-greedy draws its random actions where the greedy ones are computed.
        device = next(iter(self.envs.values())).device if self.envs else None
        action_spec = model.action_spec.to(device) if device is not None else model.action_spec
        if make_policy is None:
            self.policy = make_exploration_policy(self.model.q_network, action_spec, epsilon)
        else:
            self.policy = make_policy(self.model)
        self.steps = steps
        self.training_sample = training_sample

    @torch.no_grad()
    def rollout(self, env: EnvBase) -> TensorDictBase:
        """``steps`` env steps of the loaded parameters' policy on ``env`` (epsilon-greedy, or
        what ``make_policy`` built)."""
        with set_exploration_type(ExplorationType.RANDOM):
            return env.rollout(self.steps, self.policy, break_when_any_done=False, auto_reset=True)

    @torch.no_grad()
    def __call__(self, state: Mapping | None, live_model: SRLModel) -> Evaluation:
        """Mean reward per step on each test track with ``state`` (or ``live_model``'s), and the
        representation diagnostics of those rollouts."""
        self.model.load_state_dict(state if state is not None else live_model.state_dict())
        mean_reward, kept = {}, {}
        embedding_key = self.model.encoder.out_keys[0]
        for track, env in self.envs.items():
            rollout = self.rollout(env)
            mean_reward[track] = rollout["next", "reward"].mean().item()
            # Only what the diagnostics read is kept across tracks (the pixels are ~24 MB each).
            kept[track] = rollout.select(embedding_key, STATE_KEY)
        if self.training_sample is None:
            return Evaluation(mean_reward, NO_DIAGNOSTICS)
        diagnostics = diagnose_rollouts(self.model.encoder, self.training_sample(), kept)
        return Evaluation(mean_reward, diagnostics)

    def close(self) -> None:
        # Not guarded by ``env.is_closed``: a single (non-batched) env such as TorcsEnv reads
        # True there from construction on, so the guard would leave its simulator running.
        for env in self.envs.values():
            env.close(raise_if_closed=False)
