"""What a recipe's ``main`` does with its Hydra config: pick the run directory, run, report."""

from __future__ import annotations

import shlex
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from torchrl_srl.training.loop import train
from torchrl_srl.training.resume import resumed_config

# hydra.run.dir (common.yaml) is the first of resume, run_dir and a dated default that is set, so
# that Hydra's own files land in the run directory instead of a stray one.
OmegaConf.register_new_resolver(
    "first_set", lambda *values: next(v for v in values if v is not None), replace=True
)


def run_recipe(cfg: DictConfig, run: Callable[[DictConfig, Path], dict[str, Any]] = train) -> None:
    """``run(cfg, run_dir)`` in ``cfg.run_dir`` or Hydra's output directory; prints a summary.

    With ``resume=<run dir>`` the run continues with its saved config and the command line's
    overrides (see :func:`~torchrl_srl.training.resume.resumed_config`).
    """
    hydra = HydraConfig.get()
    if cfg.resume:
        cfg = resumed_config(cfg, hydra.overrides.task, groups=hydra.runtime.choices.keys())
        run_dir = Path(cfg.resume)
    else:
        run_dir = Path(cfg.run_dir or hydra.runtime.output_dir)
    resume_command = shlex.join([sys.executable, sys.argv[0], f"resume={run_dir}"])
    try:
        result = run(cfg, run_dir)
    except KeyboardInterrupt:  # a second Ctrl-C: stopped at once, the last checkpoint is kept
        print(f"stopped at once; continue from the last checkpoint with: {resume_command}")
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
