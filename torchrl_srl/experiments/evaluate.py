"""A saved or committed run's best parameters on any tracks, on demand.

    python -m torchrl_srl.experiments.evaluate results/fig3-short/alt/track1/seed0

rebuilds the run's model and envs from its ``config.yaml``, loads the parameters its
evaluations ran (a run directory's latest checkpoint, or an exported run's
``best_parameters.pt``; ``--parameters final``: ``model.pt``) and drives the evaluation policy
(§IV: epsilon = ``eval.epsilon``, no learning) for ``eval.steps`` env steps (``--steps N``) on
each track: by default the training track, then the test tracks; ``--tracks`` names others.
It prints the mean reward per step on each (``--json``: one line per track). The figure is a
fresh sample of what the run's ``eval.jsonl`` records, not a replay of it: the evaluation envs
and the epsilon draws are seeded by ``--seed``.

From Python: :func:`evaluate_run` (the mean reward per step) and :func:`diagnose_run` (the
representation diagnostics, ``python -m torchrl_srl.diagnostics <run dir>``) on a run
:func:`rebuild_run` makes again from its ``config.yaml``. :func:`diagnose_run` runs the
evaluation policy for ``eval.steps`` steps on the training track and on each test track; the
training track's rollout stands in for the replay-buffer sample of an online evaluation (a
saved run may have none), so the probes are fitted on the states the evaluated policy visits
there.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
from collections.abc import Callable
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import EnvBase

from torchrl_srl.diagnostics import RepresentationDiagnostics
from torchrl_srl.errors import input_errors
from torchrl_srl.experiments.status import EXPORTED_MARK as EXPORTED_BEST
from torchrl_srl.training.agent import build_model, run_env_kwargs
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.evaluation import Evaluator
from torchrl_srl.training.factory import available_modalities, make_env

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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", help="a run directory or an exported run (with config.yaml)")
    parser.add_argument("--tracks", nargs="+", help="tracks to drive (default: train, then test)")
    parser.add_argument(
        "--parameters",
        choices=PARAMETERS,
        default="best",
        help="best: the best-episode parameters its evaluations ran; final: model.pt",
    )
    parser.add_argument("--steps", type=int, default=None, help="env steps per track")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="one JSON line per track")
    args = parser.parse_args(argv)
    if args.steps is not None and args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    results = evaluate_run(
        args.run_dir, args.tracks, parameters=args.parameters, steps=args.steps, seed=args.seed
    )
    cfg = OmegaConf.load(Path(args.run_dir) / "config.yaml")
    steps = args.steps or cfg.eval.steps
    if args.json:
        for track, mean_reward in results.items():
            print(json.dumps({"track": track, "mean_reward": mean_reward, "steps": steps}))
        return
    names = {t: f"{t} (train)" if t == cfg.env.train_track else t for t in results}
    width = max(map(len, names.values()))
    for track, mean_reward in results.items():
        print(f"{names[track]:<{width}} {mean_reward:>9.3f} reward/step")
    print(
        f"evaluate: {cfg.method} trained on {cfg.env.train_track}, {args.parameters} parameters, "
        f"{steps} steps a track, seed {args.seed}"
    )


if __name__ == "__main__":
    with input_errors():  # a bad argument or input file: one short message
        main()
