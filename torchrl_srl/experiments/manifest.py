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
    track_set: str = "procedural",
    coefs_table: dict[str, str] | None = None,
) -> Path:
    """Write the folder's manifest: the runs of every launch into it so far, this one's added
    (a launch of some variants or tracks does not drop the others'). Refuses a folder whose runs
    were launched with other sensors or another c_i table (``coefs_table``: its name and hash;
    its complete runs would otherwise count as this launch's).
    """
    path = folder / MANIFEST
    earlier = []
    if path.exists():
        previous = OmegaConf.load(path)
        earlier = OmegaConf.to_container(previous.runs)
        before = previous.get("modalities")
        if before != modalities:
            raise ValueError(
                f"{folder} holds runs launched with modalities={before}, not {modalities}: "
                "launch with the same modalities, or into another results_root"
            )
        table_before = previous.get("coefs_table")
        if table_before is not None and coefs_table is not None and table_before != coefs_table:
            raise ValueError(
                f"{folder} holds runs launched with the c_i table "
                f"{OmegaConf.to_container(table_before)}, not {coefs_table}: launch into "
                "another results_root"
            )
        if coefs_table is None and table_before is not None:
            coefs_table = OmegaConf.to_container(table_before)
    folder.mkdir(parents=True, exist_ok=True)
    manifest = {
        "experiment": experiment.name,
        "figure": experiment.figure,
        "budget": budget,
        "seeds": seeds,
        "modalities": modalities,  # null: each recipe's own (all three sensors)
        "track_set": track_set,
        "coefs_table": coefs_table,  # null: each run calibrated its own c_i
        "compare": OmegaConf.to_container(experiment.get("compare", [])),
        "claims": OmegaConf.to_container(experiment.get("claims", [])),
        "claims_by": experiment.get("claims_by", "paper"),
    }
    launched = [
        {
            "variant": run.variant,
            "train_track": run.train_track,
            "seed": run.seed,
            "dir": os.path.relpath(results_root / run.run_id / run.records_subdir, folder),
        }
        for run in runs
        if run.variant != DATASET_ID
    ]
    dirs = {run["dir"] for run in launched}
    all_runs = [run for run in earlier if run["dir"] not in dirs] + launched
    manifest["variants"] = [
        v for v in experiment.variants if any(r["variant"] == v for r in all_runs)
    ]
    manifest["runs"] = sorted(
        all_runs, key=lambda r: (manifest["variants"].index(r["variant"]), r["seed"], r["dir"])
    )
    OmegaConf.save(OmegaConf.create(manifest), path)
    return path


def relaunch_command(manifest: DictConfig) -> str:
    """The ``recipes/reproduce.py`` command line that launches the manifest's grid again."""
    words = [
        "python recipes/reproduce.py",
        f"experiment={manifest.experiment}",
        f"budget={manifest.budget}",
        f"seeds={manifest.seeds}",
    ]
    track_set = manifest.get("track_set", "procedural")
    if track_set != "procedural":
        words.append(f"tracks={track_set}")
    if manifest.get("modalities") is not None:
        words.append(f"'modalities=[{','.join(manifest.modalities)}]'")
    return " ".join(words)


def read_manifest(folder: Path) -> DictConfig:
    path = Path(folder) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(
            f"{folder} has no {MANIFEST}: not a results folder written by recipes/reproduce.py "
            "(expected <results_root>/<experiment>-<budget>/)"
        )
    return OmegaConf.load(path)
