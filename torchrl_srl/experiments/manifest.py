"""``<folder>/experiment.yaml``: which runs an experiment's results folder stands for.

:mod:`recipes/reproduce.py <torchrl_srl.experiments.launch>` writes it before launching; the
report reads it to know the runs it must find. Run directories are stored relative to the
folder (a run shared with another experiment lies in that experiment's folder, ``../``), so a
results root can be moved or committed as a whole and reported anywhere.
"""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_srl.experiments.grid import DATASET_ID, RunSpec

MANIFEST = "experiment.yaml"


def write_manifest(
    folder: Path,
    results_root: Path,
    experiment: DictConfig,
    runs: list[RunSpec],
    *,
    budget: str,
    seeds: int,
    modalities: list[str] | None = None,
) -> Path:
    """Write the folder's manifest; refuses a folder whose runs were launched with other sensors
    (its complete runs would otherwise count as this launch's)."""
    path = folder / MANIFEST
    if path.exists():
        before = OmegaConf.load(path).get("modalities")
        if before != modalities:
            raise ValueError(
                f"{folder} holds runs launched with modalities={before}, not {modalities}: "
                "launch with the same modalities, or into another results_root"
            )
    folder.mkdir(parents=True, exist_ok=True)
    manifest = {
        "experiment": experiment.name,
        "figure": experiment.figure,
        "budget": budget,
        "seeds": seeds,
        "modalities": modalities,  # null: each recipe's own (all three sensors)
        "variants": [v for v in experiment.variants if any(r.variant == v for r in runs)],
        "compare": OmegaConf.to_container(experiment.get("compare", [])),
        "runs": [
            {
                "variant": run.variant,
                "train_track": run.train_track,
                "seed": run.seed,
                "dir": os.path.relpath(results_root / run.run_id / run.records_subdir, folder),
            }
            for run in runs
            if run.variant != DATASET_ID
        ],
    }
    OmegaConf.save(OmegaConf.create(manifest), path)
    return path


def read_manifest(folder: Path) -> DictConfig:
    path = Path(folder) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(
            f"{folder} has no {MANIFEST}: not a results folder written by recipes/reproduce.py "
            "(expected <results_root>/<experiment>-<budget>/)"
        )
    return OmegaConf.load(path)
