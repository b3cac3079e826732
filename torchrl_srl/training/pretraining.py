"""Pre-training (§V "Pre-training"): a fixed dataset from a separate track, then on-line learning.

Three stages, each in its own sub-directory of the run directory:

1. ``collect/`` (or ``pretrain.dataset``, a directory several runs share): an ``rl``
   controller learns on the pre-training track for ``pretrain.collect_steps`` env steps; the
   transitions it experienced (its replay buffer) are the fixed dataset.
2. ``pretrain/``: the model is re-initialised and trained on that dataset alone, with the SRL
   objectives (``pretrain.objective=srl``) or the SRL objectives plus the RL loss (eq. 9,
   ``srl_rl``), for K * N / k updates; with ``srl.coefs=auto`` the c_i are first calibrated
   on the dataset (§III-A, as an on-line run does at its first update) and written to
   ``pretrain/coefs.json``; writes ``pretrain/model.pt``.
3. ``train/``: on-line learning on the training track from the pre-trained model with
   ``method`` ``rl`` or ``alt``, or ``fixed`` (the representation frozen: only the RL decoder,
   the Q head, learns), evaluated on the test tracks as usual.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.methods.registry import METHODS
from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import calibrate_coefficients, embedding_gradient_norms
from torchrl_srl.run_lock import RunLock
from torchrl_srl.training.agent import dynamic_settings, make_updater, replay_transform
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.factory import check_track
from torchrl_srl.training.loop import train
from torchrl_srl.training.resume import (
    CONFIG_FILE,
    check_records,
    check_resumable,
    prepare_run_dir,
    saved_config,
)
from torchrl_srl.training.validation import validate_config

log = logging.getLogger(__name__)


def pretrain_and_train(cfg: DictConfig, run_dir: str | Path) -> dict[str, Any]:
    """Run the three stages, holding the run directory's lock; returns the final stage's
    counters."""
    with RunLock(run_dir):
        return _pretrain_and_train(cfg, Path(run_dir))


def check_pretraining(cfg: DictConfig, run_dir: Path) -> None:
    """What the three stages check before the first builds anything (and a resume's changes)."""
    then_methods = (*METHODS.names(after_pretraining=True), "fixed")
    if cfg.method not in then_methods:
        raise ValueError(
            f"unknown method {cfg.method!r} after pre-training: expected {then_methods}"
        )
    METHODS.get(cfg.pretrain.objective, what="pretrain.objective", pretraining=True)
    if cfg.pretrain.track in (cfg.env.train_track, *cfg.env.test_tracks):
        raise ValueError(
            f"pretrain.track {cfg.pretrain.track!r} must be a separate track, not one of the "
            f"training/test tracks {[cfg.env.train_track, *cfg.env.test_tracks]}"
        )
    try:
        check_track(cfg.env.backend, cfg.pretrain.track)
    except ValueError as err:
        raise ValueError(f"pretrain.track: {err}") from None
    validate_config(_online(cfg))  # fail before the first stage, not after it
    if cfg.resume:
        check_resumable(saved_config(run_dir), cfg)
        for stage in ("collect", "train"):
            check_records(run_dir / stage)


def _online(cfg: DictConfig) -> DictConfig:
    """Stage 3's config (before it knows the pre-trained model)."""
    return OmegaConf.merge(
        cfg,
        {
            "method": "rl" if cfg.method == "fixed" else cfg.method,
            "init": {"fixed_representation": cfg.method == "fixed"},
        },
    )


def _pretrain_and_train(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    check_pretraining(cfg, run_dir)
    online = _online(cfg)
    prepare_run_dir(cfg, run_dir)

    # 1. The fixed dataset: what an rl controller experiences on the pre-training track.
    collect_dir = Path(cfg.pretrain.dataset) if cfg.pretrain.dataset else run_dir / "collect"
    dataset, stopped = collect_dataset(cfg, collect_dir)
    if stopped is not None:  # a signal stopped the collection: its checkpoint resumes it
        return stopped

    # 2. Pre-training on the dataset alone.
    pretrain_dir = run_dir / "pretrain"
    if not (pretrain_dir / "model.pt").exists():
        _pretrain(cfg, dataset, pretrain_dir)

    # 3. On-line learning from the pre-trained model.
    online = OmegaConf.merge(online, {"init": {"model": str(pretrain_dir / "model.pt")}})
    return train(_stage(online, run_dir / "train"), run_dir=run_dir / "train")


def collect_dataset(
    cfg: DictConfig, collect_dir: Path
) -> tuple[TensorDictReplayBuffer | None, dict[str, Any] | None]:
    """Stage 1 into ``collect_dir`` (reused when finished; continued with ``resume``).

    Returns (dataset, None), or (None, the collection's counters) when a signal stopped it.
    """
    collect = OmegaConf.merge(
        cfg,
        {
            "method": "rl",
            "total_steps": cfg.pretrain.collect_steps,
            "env": {"train_track": cfg.pretrain.track},
            "checkpoint": {"include_replay_buffer": True},
        },
    )
    if not (collect_dir / "model.pt").exists():  # a re-run reuses a finished collection
        collected = train(_stage(collect, collect_dir), run_dir=collect_dir)
        if collected["stopped_by"]:
            return None, collected
    dataset = _load_dataset(collect_dir, collect.buffer.capacity, replay_transform(cfg))
    log.info("pre-training dataset: %d transitions from %s", len(dataset), cfg.pretrain.track)
    return dataset, None


def _stage(cfg: DictConfig, stage_dir: Path) -> DictConfig:
    """A stage's config: in its own directory, continued there when the run is resumed."""
    resume = str(stage_dir) if cfg.resume and (stage_dir / CONFIG_FILE).exists() else None
    return OmegaConf.merge(cfg, {"run_dir": str(stage_dir), "resume": resume})


def _pretrain(cfg: DictConfig, dataset: TensorDictReplayBuffer, pretrain_dir: Path) -> None:
    pretrain_dir.mkdir(parents=True, exist_ok=True)
    stored = dataset.storage[0].keys()
    modalities = tuple(m for m in cfg.env.modalities if m in stored)
    torch.manual_seed(cfg.seed)  # the same initial model as a run without pre-training
    model = make_srl_model(modalities, embedding_dim=cfg.model.embedding_dim)
    coefs = None if isinstance(cfg.srl.coefs, str) else dict(cfg.srl.coefs)
    # The dataset trains the whole model, whatever the on-line stage then leaves fixed.
    updater = make_updater(cfg, model, cfg.pretrain.objective, coefs, trainable="all")
    num_updates = UpdateSchedule(cfg.pretrain.sample_reuse, cfg.buffer.batch_size).updates_for(
        len(dataset)
    )
    # The loss this objective trains: without an RL term the reference is the SRL norms'
    # median (calibrate_coefficients), so the pixel auto-encoder no longer dominates.
    loss = updater.srl_only_loss if cfg.pretrain.objective == "srl" else updater.sim_loss
    if cfg.srl.coefs in ("auto", "dynamic") and loss.terms:
        batches = [updater.sample(dataset, cfg.buffer.batch_size) for _ in range(8)]
        chosen = calibrate_coefficients(loss, batches, printer=log.info)
        updater.set_coefs(chosen)
        (pretrain_dir / "coefs.json").write_text(json.dumps(chosen, indent=1, sort_keys=True))
        if cfg.srl.coefs == "dynamic":  # then kept at the rule while pre-training
            dynamic = updater.scale_dynamically(**dynamic_settings(cfg), loss=loss)
            dynamic.seed(embedding_gradient_norms(loss, batches))
    metrics = updater.run(dataset, num_updates, cfg.buffer.batch_size)
    log.info("pre-trained %d updates: %s", num_updates, metrics)
    if updater.dynamic is not None:
        log.info("c_i at the end of pre-training: %s", loss.coefs())
    # Written under another name, then renamed: model.pt marks the stage as finished.
    partial = pretrain_dir / "model.pt.partial"
    torch.save(model.state_dict(), partial)
    os.replace(partial, pretrain_dir / "model.pt")


def _load_dataset(collect_dir: Path, capacity: int, transform) -> TensorDictReplayBuffer:
    latest = Checkpointer(collect_dir, {}).latest()
    if latest is None:
        raise FileNotFoundError(f"{collect_dir} has no checkpoint that verifies to pre-train on")
    dataset = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), transform=transform)
    dataset.loads(latest / "replay_buffer")
    return dataset
