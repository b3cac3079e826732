"""The evaluation protocol (§IV, Fig. 3, appendix).

Every 10^4 env steps the parameters that gave the best training-episode performance so far are
run on each test track for 2000 env steps with epsilon = 0.05 and no learning; the figure is the
mean reward per step over those 2000 steps (episodes restart as they end).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping

import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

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


class Evaluator:
    """Runs the best parameters on the test tracks.

    Args:
        model: the trained model (only its structure is used; parameters come from ``best``).
        make_env: track name -> a single-car env (built once per track and reused).
        tracks: test track names; steps: env steps per track; epsilon: exploration.
    """

    def __init__(
        self,
        model: SRLModel,
        make_env: Callable[[str], EnvBase],
        tracks: list[str],
        *,
        steps: int = 2000,
        epsilon: float = 0.05,
    ) -> None:
        if steps < 1:
            raise ValueError(f"eval steps must be >= 1, got {steps!r}")
        self.model = copy.deepcopy(model)
        self.policy = make_exploration_policy(self.model.q_network, model.action_spec, epsilon)
        self.envs = {track: make_env(track) for track in tracks}
        self.steps = steps

    @torch.no_grad()
    def __call__(self, state: Mapping | None, live_model: SRLModel) -> dict[str, float]:
        """Mean reward per step on each test track with ``state`` (or ``live_model``'s)."""
        self.model.load_state_dict(state if state is not None else live_model.state_dict())
        results = {}
        for track, env in self.envs.items():
            with set_exploration_type(ExplorationType.RANDOM):
                rollout = env.rollout(
                    self.steps, self.policy, break_when_any_done=False, auto_reset=True
                )
            results[track] = rollout["next", "reward"].mean().item()
        return results

    def close(self) -> None:
        for env in self.envs.values():
            if not env.is_closed:
                env.close()
