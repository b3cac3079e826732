"""What a recipe's ``main`` does with its Hydra config: pick the run directory, run, report."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from torchrl_srl.training.loop import train


def run_recipe(cfg: DictConfig, run: Callable[[DictConfig, Path], dict[str, Any]] = train) -> None:
    """``run(cfg, run_dir)`` in ``cfg.run_dir`` or Hydra's output directory; prints a summary."""
    run_dir = Path(cfg.run_dir or HydraConfig.get().runtime.output_dir)
    result = run(cfg, run_dir)
    print(
        f"done: {result['env_steps']} env steps, {result['num_updates']} updates "
        f"in {result['run_dir']}"
    )
