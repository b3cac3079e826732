"""A run's agent built from its config: env settings, model, updater and exploration policy.

What on-line training (:class:`~torchrl_srl.training.run.Run`), pre-training
(:mod:`~torchrl_srl.training.pretraining`) and a saved run's evaluation
(:mod:`~torchrl_srl.experiments.evaluate`) build alike, from one ``config.yaml``. The method's
registry entry names its updater class; the class says what it needs: a Q-network model
explored epsilon-greedily, or (``explores_by_policy``) an actor-critic whose policy explores.
"""

from __future__ import annotations

import logging
import operator
from collections.abc import Mapping
from typing import Any

import torch
from omegaconf import DictConfig

from torchrl_srl._torchrl_private import fast_paths
from torchrl_srl.envs.augmentation import RandomShift
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.methods.base import BaseUpdater
from torchrl_srl.methods.registry import METHODS
from torchrl_srl.modules import make_srl_model
from torchrl_srl.modules.actor_critic import make_sac_model
from torchrl_srl.modules.model import PAPER_RECONSTRUCTED
from torchrl_srl.objectives import supported_terms
from torchrl_srl.training.factory import make_exploration_policy

log = logging.getLogger(__name__)


def run_env_kwargs(cfg: DictConfig) -> dict[str, Any]:
    """The :func:`~torchrl_srl.training.factory.make_env` arguments every env of a run shares
    (all but track, cars, modalities and seed)."""
    rules = TerminationRules(
        grace_period_s=cfg.env.grace_period_s,
        stop_speed_mps=cfg.env.stop_speed_mps,
        max_episode_steps=cfg.env.max_episode_steps,
    )
    return dict(
        backend=cfg.env.backend,
        frame_skip=cfg.env.frame_skip,
        rules=rules,
        device=cfg.device,
        runoff_m=cfg.env.runoff_m,
        # Run directories saved before env.actions existed hold discrete-action runs.
        actions=cfg.env.get("actions", "discrete"),
        torchrl_fast_paths=fast_paths(cfg),
    )


def replay_transform(cfg: DictConfig) -> RandomShift | None:
    """What the updates' replay batches go through: DrQ's random shift of the pixels by up to
    ``buffer.random_shift`` pixels, or nothing (0, the paper's setting)."""
    # Run directories saved before buffer.random_shift existed shift nothing.
    pad = cfg.buffer.get("random_shift", 0)
    return RandomShift(pad) if pad else None


def make_updater(
    cfg: DictConfig, model, method: str, coefs: dict | None, **overrides: Any
) -> BaseUpdater:
    """``method``'s updater on ``model`` (the class its registry entry names), with the settings
    ``cfg`` gives: the one place on-line training and pre-training build theirs.

    ``coefs``: the c_i (None: calibrated later); ``overrides``: settings in place of ``cfg``'s.
    """
    updater_class = METHODS.get(method).updater
    terms = [] if method == "rl" else supported_terms(cfg.srl.terms, model)
    settings = dict(
        terms=terms,
        probe=[t for t in cfg.srl.probe if t in terms],
        coefs=coefs,
        srl_coef=cfg.srl.srl_coef,
        gamma=cfg.rl.gamma,
        lr=cfg.optim.lr,
        betas=tuple(cfg.optim.betas),
        max_grad_norm=cfg.optim.max_grad_norm,
        # The learner's rewards are eq. (12) times this; replay and logs keep eq. (12).
        reward_scale=cfg.rl.reward_scale,
    )
    if updater_class.explores_by_policy:  # SAC: soft target critics, a learned temperature
        settings |= dict(tau=cfg.sac.tau, alpha_init=cfg.sac.alpha_init)
    else:  # DQN's: a copied target network, Q-fix and alt's phases
        settings |= dict(
            qfix_coef=1.0 if isinstance(cfg.srl.qfix_coef, str) else float(cfg.srl.qfix_coef),
            # Run directories saved before srl.qfix_actions existed held all action values.
            qfix_actions=cfg.srl.get("qfix_actions", "all"),
            target_update_interval=cfg.rl.target_update_interval,
            alt_phase_updates=cfg.srl.alt_phase_updates,
            trainable="q_head" if cfg.init.fixed_representation else "all",
            compile=cfg.compile,
            # Run directories saved before precision existed computed in fp32.
            precision=cfg.get("precision", "fp32"),
            torchrl_fast_paths=fast_paths(cfg),
        )
    return updater_class(model, method, **(settings | overrides))


def dynamic_settings(cfg: DictConfig) -> dict[str, int]:
    """``srl.coefs=dynamic``'s measurement interval and averaging horizon, in updates."""
    return dict(
        refresh_every=cfg.srl.dynamic.refresh_updates, horizon=cfg.srl.dynamic.horizon_updates
    )


def build_model(cfg: DictConfig, action_spec, modalities):
    """A run's model as initialised (``cfg.method``'s kind, on ``cfg.device``), and the model ->
    evaluation policy builder (None: the Evaluator's epsilon-greedy on the Q-network)."""
    if METHODS.get(cfg.method).updater.explores_by_policy:
        model = make_sac_model(
            modalities,
            action_spec,
            embedding_dim=cfg.model.embedding_dim,
            hidden=tuple(cfg.sac.hidden),
            reconstruct=[m for m in PAPER_RECONSTRUCTED if m in modalities],
        ).to(cfg.device)
        # Collection samples the actor's TanhNormal; evaluation takes its mean action.
        return model, operator.attrgetter("greedy_policy")
    return make_srl_model(modalities, embedding_dim=cfg.model.embedding_dim).to(cfg.device), None


def make_agent(cfg: DictConfig, env, modalities, coefs):
    """``cfg.method``'s model (from ``init.model`` if set), updater and exploration policy, and
    the model -> evaluation policy builder (None: the Evaluator's epsilon-greedy on the
    Q-network)."""
    model, eval_policy = build_model(cfg, env.action_spec, modalities)
    if cfg.init.model:
        load_initial_model(cfg, model)
        log.info("initialised the model from %s", cfg.init.model)
    updater = make_updater(cfg, model, cfg.method, coefs)
    if updater.explores_by_policy:
        return model, updater, model.policy, eval_policy
    explore = make_exploration_policy(model.q_network, env.action_spec, cfg.rl.epsilon)
    return model, updater, explore, eval_policy


def load_initial_model(cfg: DictConfig, model: torch.nn.Module) -> None:
    """``init.model`` into ``model``; a file saved from another model (e.g. pre-training's
    Q-network model for ``sac``) fails naming the file, the model expected and how they differ."""
    path = cfg.init.model
    state = torch.load(path, map_location=cfg.device)
    expected = f"a state_dict of the {type(model).__name__} of method {cfg.method!r}"
    if not isinstance(state, Mapping):
        raise ValueError(f"init.model={path!r}: expected {expected}, got a {type(state).__name__}")
    wanted = model.state_dict()

    def modules(keys) -> str:
        return ", ".join(sorted({key.split(".")[0] for key in keys})) or "none"

    lacking, extra = wanted.keys() - state.keys(), state.keys() - wanted.keys()
    if lacking or extra:
        raise ValueError(
            f"init.model={path!r}: expected {expected}, got one that lacks entries under "
            f"{modules(lacking)} and has entries under {modules(extra)} the model has not"
        )

    def shapes(entries) -> dict[str, tuple]:
        return {key: tuple(getattr(value, "shape", ())) for key, value in entries.items()}

    given, own = shapes(state), shapes(wanted)
    reshaped = [key for key in given if given[key] != own[key]]
    if reshaped:  # e.g. another model.embedding_dim
        first = reshaped[0]
        raise ValueError(
            f"init.model={path!r}: expected {expected}, got one whose entries under "
            f"{modules(reshaped)} have other shapes ({first}: {given[first]}, the model's "
            f"{own[first]})"
        )
    model.load_state_dict(state)
