"""Copy a results folder's small records into a folder meant for git.

    python -m torchrl_srl.experiments.export /scratch/results/fig3-torcs-40k results/fig3-torcs-40k

For every complete run (``model.pt`` exists) it copies ``config.yaml``, ``episodes.jsonl`` and
``eval.jsonl`` and writes ``best_parameters.pt``: the best-so-far parameters the last evaluation
ran (from the last checkpoint), so that anyone can evaluate them on other tracks
(:mod:`~torchrl_srl.experiments.evaluate`). Where the records name the run's directory on the
machine it ran on, the copy names the run by its place in the folder (``"run":
"alt/track1/seed0"``) and its config's ``run_dir`` is null (a re-run picks its own). The folder's
manifest (``experiment.yaml``) comes along, so the copy is what
:mod:`~torchrl_srl.experiments.report` reads. Checkpoints, replay buffers and TensorBoard files
stay behind. Runs already exported are skipped; runs not complete yet are listed and left out, so
exporting after each finished run accumulates a campaign.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
from pathlib import Path

import torch

from torchrl_srl.errors import input_errors
from torchrl_srl.experiments.manifest import MANIFEST, read_manifest
from torchrl_srl.experiments.status import EXPORTED_MARK
from torchrl_srl.jsonl import read_records
from torchrl_srl.training.checkpoint import Checkpointer

RECORDS = ("config.yaml", "episodes.jsonl", "eval.jsonl")
BEST_PARAMETERS = EXPORTED_MARK


def export_run(run_dir: Path, dest: Path, name: str | None = None) -> None:
    """``run_dir``'s records and best parameters into ``dest`` (written last: it marks the
    copy); the records name the run ``name`` (default: ``dest``'s folder name)."""
    latest = Checkpointer(run_dir, {}).latest()
    if latest is None:
        raise FileNotFoundError(f"{run_dir} has no checkpoint to take the best parameters from")
    dest.mkdir(parents=True, exist_ok=True)
    for record in RECORDS:
        shutil.copy2(run_dir / record, dest / record)
    relocate_records(dest, name or dest.name)
    best = torch.load(latest / "state.pt", map_location="cpu", weights_only=False)["best"]
    partial = dest / f"{BEST_PARAMETERS}.partial"
    torch.save({"best_mean_reward": best["best_mean_reward"], "state": best["state"]}, partial)
    partial.replace(dest / BEST_PARAMETERS)


def relocate_records(dest: Path, name: str) -> None:
    """In place: each JSON-lines record's ``"run"`` becomes ``name`` and ``config.yaml``'s
    ``run_dir`` null; every other byte stays (records are written by ``json.dumps``, which
    reads back what it wrote)."""
    for record in RECORDS:
        path = dest / record
        if record.endswith(".jsonl"):
            lines = read_records(path)
            text = "".join(
                json.dumps(line | {"run": name} if "run" in line else line) + "\n" for line in lines
            )
        else:
            text = re.sub(r"^run_dir: .*$", "run_dir: null", path.read_text(), flags=re.M)
        path.write_text(text)


def export_folder(folder: Path, dest: Path) -> tuple[list[str], list[str]]:
    """Export every complete run of the results ``folder``; returns (exported, not complete)."""
    folder, dest = Path(folder), Path(dest)
    manifest = read_manifest(folder)
    exported, pending = [], []
    for run in manifest.runs:
        # A variant shared with another experiment has its run in that one's folder
        # (``../fig3-torcs-40k/alt/...``): normalised, its target is there even before ``dest``
        # exists, and its records name it as that folder's own export does.
        source, target = (folder / run.dir).resolve(), Path(os.path.normpath(dest / run.dir))
        if (target / BEST_PARAMETERS).exists():
            continue  # exported before (its source may be gone, or an export itself)
        if not (source / "model.pt").exists():
            pending.append(run.dir)
            continue
        export_run(source, target, _name_in_its_folder(run.dir))
        exported.append(run.dir)
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(folder / MANIFEST, dest / MANIFEST)
    return exported, pending


def _name_in_its_folder(run_dir: str) -> str:
    """``alt/track1/seed0`` for ``alt/track1/seed0`` and for ``../fig3-short/alt/track1/seed0``."""
    parts = Path(run_dir).parts
    return str(Path(*parts[2:])) if parts[0] == os.pardir else run_dir


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a results folder written by reproduce.py")
    parser.add_argument("dest", type=Path, help="where the small records go (e.g. in git)")
    args = parser.parse_args(argv)
    exported, pending = export_folder(args.folder, args.dest)
    for run in exported:
        print(f"exported {run}")
    if pending:
        print(f"not complete yet, left out: {pending}")
    print(f"export: {len(exported)} runs exported, {len(pending)} not complete, into {args.dest}")


if __name__ == "__main__":
    with input_errors():  # a bad argument or input file: one short message
        main()
