"""One training run of the paper's protocol (§III-IV): collect, store, update, evaluate, save.

:func:`train` is what every recipe calls with its Hydra config; its loop is the protocol, the
state it acts on a :class:`~torchrl_srl.training.run.Run`. In order: after each collected chunk
(``env.num_envs`` complete episodes, i.e. the paper's "after each episode" for one car) the
transitions enter the replay buffer, and :class:`~torchrl_srl.methods.UpdateSchedule` decides
the number of updates (K * N_new / k), which the method's :class:`~torchrl_srl.methods.Updater`
runs. Every ``eval.interval_steps`` env steps the best parameters so far are evaluated on the
test tracks; every ``checkpoint.interval_steps`` the run is checkpointed. ``resume=<run dir>``
continues a killed run from its latest checkpoint.

The run directory holds ``config.yaml`` (the resolved config), ``tb/`` (TensorBoard),
``episodes.jsonl`` and ``eval.jsonl`` (the records :func:`~torchrl_srl.experiments.track_scales`
aggregates), ``checkpoints/`` and, at the end, ``model.pt`` (the final model's state_dict).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from torchrl_srl.run_lock import RunLock
from torchrl_srl.training.run import Run
from torchrl_srl.training.validation import validate_config


def train(cfg: DictConfig, run_dir: str | Path) -> dict[str, Any]:
    """Run (or, with ``cfg.resume``, continue) one training run; returns its final counters.

    The run directory is locked for the whole run (:class:`RunLock`): ``RunLocked`` names the
    trainer that already holds it. SIGINT/SIGTERM stop the run at the end of the current chunk,
    checkpointed; then ``stopped_by`` names the signal and no final model is saved."""
    run_dir = Path(cfg.resume or run_dir)
    validate_config(cfg)
    with RunLock(run_dir), Run(cfg, run_dir) as run:
        for batch in run.chunks():  # whole episodes, by the exploration policy
            run.store(batch)  # into replay; the episodes into the records and best parameters
            run.update(batch.numel())  # K * N_new / k updates of the method
            if run.evaluation_due():  # every eval.interval_steps, and at the end
                run.evaluate()  # the best parameters so far, on the test tracks
            if run.checkpoint_due():
                run.checkpoint()
            if run.finished or run.stop_requested:
                break
        run.save_final_model()
    return run.summary()
