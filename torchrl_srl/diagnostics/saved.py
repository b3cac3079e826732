"""The representation diagnostics of a saved run, on demand.

:func:`diagnose_run` rebuilds a run's model and envs from its ``config.yaml``, loads its best
parameters (what its evaluations ran) or its final ``model.pt``, and runs the evaluation policy
for ``eval.steps`` steps on the training track and on each test track. The training track's
rollout stands in for the replay-buffer sample of an online evaluation (a saved run may have
none), so the probes are fitted on the states the evaluated policy visits there.
"""

from __future__ import annotations

import functools
from pathlib import Path

import torch
from omegaconf import OmegaConf

from torchrl_srl.diagnostics.representation import RepresentationDiagnostics
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.evaluation import Evaluator
from torchrl_srl.training.factory import available_modalities, make_env
from torchrl_srl.training.loop import run_env_kwargs

PARAMETERS = ("best", "final")


def load_parameters(run_dir: Path, parameters: str, device: str = "cpu") -> dict:
    """``best``: the latest checkpoint's best-episode parameters; ``final``: ``model.pt``."""
    if parameters == "final":
        path = run_dir / "model.pt"
        if not path.exists():
            raise FileNotFoundError(f"no final model {path}: the run has not finished")
        return torch.load(path, map_location=device)
    if parameters != "best":
        raise ValueError(f"unknown parameters {parameters!r}: expected one of {PARAMETERS}")
    checkpoint = Checkpointer(run_dir, {}).latest()
    if checkpoint is None:
        raise FileNotFoundError(f"no complete checkpoint under {run_dir}/checkpoints")
    best = torch.load(checkpoint / "state.pt", map_location=device, weights_only=False)["best"]
    if best["state"] is None:
        raise ValueError(f"checkpoint {checkpoint} holds no best parameters (no episode ended)")
    return best["state"]


def diagnose_run(
    run_dir: str | Path, *, parameters: str = "best", steps: int | None = None, seed: int = 0
) -> tuple[str, RepresentationDiagnostics]:
    """(training track, diagnostics) of the run in ``run_dir``; ``steps`` defaults to
    the run's ``eval.steps``."""
    run_dir = Path(run_dir)
    config = run_dir / "config.yaml"
    if not config.exists():
        raise FileNotFoundError(f"{run_dir} is not a run directory: it has no config.yaml")
    cfg = OmegaConf.load(config)
    state = load_parameters(run_dir, parameters, cfg.device)
    torch.manual_seed(seed)
    make = functools.partial(make_env, num_envs=1, seed=seed, **run_env_kwargs(cfg))
    train_env = make(track=cfg.env.train_track, modalities=tuple(cfg.env.modalities))
    modalities = available_modalities(train_env, tuple(cfg.env.modalities))
    model = make_srl_model(modalities, embedding_dim=cfg.model.embedding_dim).to(cfg.device)
    evaluator = Evaluator(
        model,
        lambda track: make(track=track, modalities=modalities),
        list(cfg.env.test_tracks),
        steps=steps or cfg.eval.steps,
        epsilon=cfg.eval.epsilon,
        training_sample=lambda: evaluator.rollout(train_env),
    )
    try:
        return cfg.env.train_track, evaluator(state, model).diagnostics
    finally:
        evaluator.close()
        train_env.close()
