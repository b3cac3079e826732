"""What a recipe's ``main`` does with its Hydra config: pick the run directory, run, report."""

from __future__ import annotations

import shlex
import shutil
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from torchrl_srl.errors import input_errors, refuse_undeclared_keys
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.loop import train
from torchrl_srl.training.resume import (
    check_records,
    check_resumable,
    resumed_config,
    saved_config,
)
from torchrl_srl.training.validation import validate_config

# hydra.run.dir (common.yaml) is the first of resume, run_dir and a dated default that is set, so
# that Hydra's own files land in the run directory instead of a stray one.
OmegaConf.register_new_resolver(
    "first_set", lambda *values: next(v for v in values if v is not None), replace=True
)


def run_recipe(
    cfg: DictConfig,
    run: Callable[[DictConfig, Path], dict[str, Any]] = train,
    check: Callable[[DictConfig, Path], None] | None = None,
) -> None:
    """``run(cfg, run_dir)`` in ``cfg.run_dir`` or Hydra's output directory; prints a summary.

    With ``resume=<run dir>`` the run continues with its saved config and the command line's
    overrides (see :func:`~torchrl_srl.training.resume.resumed_config`). ``check(cfg, run_dir)``
    (default: :func:`check_training`) checks the config first: a bad value ends the command
    with a short message (:func:`~torchrl_srl.errors.input_errors`) and no run directory.
    """
    hydra = HydraConfig.get()
    try:
        with input_errors():
            refuse_undeclared_keys(hydra.job.config_name, list(hydra.overrides.task))
            if cfg.resume:
                cfg = resumed_config(cfg, hydra.overrides.task, groups=hydra.runtime.choices.keys())
                run_dir = Path(cfg.resume)
            else:
                run_dir = Path(cfg.run_dir or hydra.runtime.output_dir)
            (check or check_training)(cfg, run_dir)
    except SystemExit:
        _remove_log_only_dir(Path(hydra.runtime.output_dir))
        raise
    resume_command = shlex.join([sys.executable, sys.argv[0], f"resume={run_dir}"])
    try:
        result = run(cfg, run_dir)
    except KeyboardInterrupt:  # a second Ctrl-C: stopped at once, the last checkpoint is kept
        if Checkpointer(run_dir, {}).checkpoints():
            print(f"stopped at once; continue from the last checkpoint with: {resume_command}")
        else:
            print(
                f"stopped at once, before the first checkpoint; start over with: {resume_command}"
            )
        raise SystemExit(130) from None
    if result.get("stopped_by"):
        print(
            f"stopped by {result['stopped_by']} at {result['env_steps']} env steps with a "
            f"checkpoint; continue with: {resume_command}"
        )
        raise SystemExit(128 + signal.Signals[result["stopped_by"]])
    print(
        f"done: {result['env_steps']} env steps, {result['num_updates']} updates "
        f"in {result['run_dir']}"
    )


def check_training(cfg: DictConfig, run_dir: Path) -> None:
    """What :func:`train` checks before it builds anything: the config, and a resume's changes."""
    validate_config(cfg)
    if cfg.resume:
        check_resumable(saved_config(run_dir), cfg)
        check_records(run_dir)


def _remove_log_only_dir(output_dir: Path) -> None:
    """Remove the directory Hydra made for a command that failed at once (its log and .hydra/,
    no more)."""
    if not output_dir.is_dir():
        return
    contents = list(output_dir.iterdir())
    if all((p.is_file() and p.suffix == ".log") or p.name == ".hydra" for p in contents):
        shutil.rmtree(output_dir)
