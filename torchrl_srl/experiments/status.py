"""Which runs of a grid are complete, which can resume, which start afresh.

A run is complete when its ``model.pt`` exists (or, exported for git, its ``best_parameters.pt``): :func:`~torchrl_srl.training.train` writes it
only after the last evaluation and checkpoint. A run with a checkpoint but no ``model.pt`` was
killed and resumes from that checkpoint (``resume=<run dir>``). A run killed before its first
checkpoint has nothing to resume; its partial records are removed so that the fresh run does
not append to them.
"""

from __future__ import annotations

import enum
import logging
import shutil
from pathlib import Path

from torchrl_srl.experiments.grid import RunSpec
from torchrl_srl.run_lock import LOCK_FILE

#: What ``torchrl_srl.experiments.export`` writes last into a run it copies.
EXPORTED_MARK = "best_parameters.pt"

log = logging.getLogger(__name__)


class RunState(enum.Enum):
    COMPLETE = "complete"
    RESUMABLE = "resumable"
    FRESH = "fresh"


def records_dir(results_root: Path, spec: RunSpec) -> Path:
    return Path(results_root) / spec.run_id / spec.records_subdir


def run_state(results_root: Path, spec: RunSpec) -> RunState:
    records = records_dir(results_root, spec)
    # An exported run (committed records and best parameters, no model.pt) is complete too:
    # launching into a folder of committed results must never restart and clear it.
    if (records / "model.pt").exists() or (records / EXPORTED_MARK).exists():
        return RunState.COMPLETE
    # Any checkpoint directory, verified or not: the resume picks the newest that verifies and
    # starts over only when none does, so records are never cleared here while one might.
    checkpoints = records / "checkpoints"
    if (checkpoints / "latest").exists() or any(checkpoints.glob("step_*")):
        return RunState.RESUMABLE
    return RunState.FRESH


def job_overrides(results_root: Path, spec: RunSpec) -> list[str]:
    """The recipe overrides that (re)start ``spec`` where it stands; clears a checkpoint-less
    partial run. A resumed pre-training run skips its finished stages
    (:func:`~torchrl_srl.training.pretraining.pretrain_and_train`)."""
    state = run_state(results_root, spec)
    if state is RunState.COMPLETE:
        raise ValueError(f"run {spec.run_id} is complete: nothing to launch")
    run_dir = Path(results_root) / spec.run_id
    overrides = [*spec.overrides, f"run_dir='{run_dir}'"]
    if state is RunState.RESUMABLE:
        return [*overrides, f"resume='{run_dir}'"]
    partial = records_dir(results_root, spec)
    if partial.exists() and any(path.name != LOCK_FILE for path in partial.iterdir()):
        log.info("removing %s: killed before its first checkpoint, it restarts", partial)
        for path in partial.iterdir():  # the lock stays: the job that clears it holds it
            if path.is_dir():
                shutil.rmtree(path)
            elif path.name != LOCK_FILE:
                path.unlink()
        if not any(partial.iterdir()):
            partial.rmdir()
    return overrides
