"""A saved run, rebuilt: its evaluation and representation diagnostics on demand.

:func:`rebuild_run` makes a run's model and envs again from its ``config.yaml`` and loads its
best parameters (what its evaluations ran: from the latest checkpoint, or from the
``best_parameters.pt`` of a run exported for git by :mod:`torchrl_srl.experiments.export`) or
its final ``model.pt``. :func:`evaluate_run` drives the evaluation policy on any tracks and
gives the mean reward per step (§IV's protocol); :func:`diagnose_run` runs it for ``eval.steps``
steps on the training track and on each test track and gives the representation diagnostics.
The training track's rollout stands in for the replay-buffer sample of an online evaluation (a
saved run may have none), so the probes are fitted on the states the evaluated policy visits
there.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import EnvBase

from torchrl_srl.diagnostics.representation import RepresentationDiagnostics
from torchrl_srl.experiments.status import EXPORTED_MARK as EXPORTED_BEST
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.evaluation import Evaluator
from torchrl_srl.training.factory import available_modalities, make_env
from torchrl_srl.training.agent import build_model, run_env_kwargs

PARAMETERS = ("best", "final")


def load_parameters(run_dir: Path, parameters: str, device: str = "cpu") -> dict:
    """``best``: the latest checkpoint's best-episode parameters, else an exported run's
    ``best_parameters.pt``; ``final``: ``model.pt``."""
    if parameters == "final":
        path = run_dir / "model.pt"
        if not path.exists():
            raise FileNotFoundError(f"no final model {path}: the run has not finished")
        return torch.load(path, map_location=device)
    if parameters != "best":
        raise ValueError(f"unknown parameters {parameters!r}: expected one of {PARAMETERS}")
    checkpoint = Checkpointer(run_dir, {}).latest()
    if checkpoint is not None:
        path = checkpoint / "state.pt"
        best = torch.load(path, map_location=device, weights_only=False)["best"]
    elif (run_dir / EXPORTED_BEST).exists():
        path = run_dir / EXPORTED_BEST
        best = torch.load(path, map_location=device, weights_only=False)
    else:
        raise FileNotFoundError(
            f"no best parameters under {run_dir}: expected a complete checkpoint in "
            f"checkpoints/ or an exported {EXPORTED_BEST}"
        )
    if best["state"] is None:
        raise ValueError(f"{path} holds no best parameters (no episode ended)")
    return best["state"]


@dataclasses.dataclass
class SavedRun:
    """A run rebuilt from its directory: ``model`` holds the loaded parameters; ``make_env``
    builds a single-car env of the run's sensors on a track; ``make_policy``: the evaluation
    policy builder (None: epsilon-greedy on the Q-network)."""

    cfg: DictConfig
    model: torch.nn.Module
    state: dict
    make_env: Callable[[str], EnvBase]
    make_policy: Callable | None


def rebuild_run(run_dir: str | Path, parameters: str = "best", seed: int = 0) -> SavedRun:
    run_dir = Path(run_dir)
    config = run_dir / "config.yaml"
    if not config.exists():
        raise FileNotFoundError(f"{run_dir} is not a run directory: it has no config.yaml")
    cfg = OmegaConf.load(config)
    state = load_parameters(run_dir, parameters, cfg.device)
    torch.manual_seed(seed)
    make = functools.partial(make_env, num_envs=1, seed=seed, **run_env_kwargs(cfg))
    probe = make(track=cfg.env.train_track, modalities=tuple(cfg.env.modalities))
    try:
        modalities = available_modalities(probe, tuple(cfg.env.modalities))
        model, make_policy = build_model(cfg, probe.action_spec, modalities)
    finally:
        probe.close()
    model.load_state_dict(state)
    return SavedRun(
        cfg, model, state, lambda track: make(track=track, modalities=modalities), make_policy
    )


def evaluate_run(
    run_dir: str | Path,
    tracks: list[str] | None = None,
    *,
    parameters: str = "best",
    steps: int | None = None,
    seed: int = 0,
) -> dict[str, float]:
    """Mean reward per step of the run's evaluation policy on each of ``tracks`` (default: the
    training track, then the test tracks), ``steps`` (default ``eval.steps``) env steps each."""
    run = rebuild_run(run_dir, parameters, seed)
    cfg = run.cfg
    if tracks is None:
        tracks = [cfg.env.train_track, *cfg.env.test_tracks]
    evaluator = Evaluator(
        run.model,
        run.make_env,
        list(tracks),
        steps=steps or cfg.eval.steps,
        epsilon=cfg.eval.epsilon,
        make_policy=run.make_policy,
    )
    try:
        return evaluator(run.state, run.model).mean_reward
    finally:
        evaluator.close()


def diagnose_run(
    run_dir: str | Path, *, parameters: str = "best", steps: int | None = None, seed: int = 0
) -> tuple[str, RepresentationDiagnostics]:
    """(training track, diagnostics) of the run in ``run_dir``; ``steps`` defaults to
    the run's ``eval.steps``."""
    run = rebuild_run(run_dir, parameters, seed)
    cfg = run.cfg
    train_env = run.make_env(cfg.env.train_track)
    evaluator = Evaluator(
        run.model,
        run.make_env,
        list(cfg.env.test_tracks),
        steps=steps or cfg.eval.steps,
        epsilon=cfg.eval.epsilon,
        training_sample=lambda: evaluator.rollout(train_env),
        make_policy=run.make_policy,
    )
    try:
        return cfg.env.train_track, evaluator(run.state, run.model).diagnostics
    finally:
        evaluator.close()
        train_env.close()
