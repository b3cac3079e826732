"""Exporting a results folder keeps what the report and a re-evaluation need, nothing more."""

import json

import torch
from omegaconf import OmegaConf

from tests.experiments.conftest import CONFIG_DIR
from tests.training.conftest import load_config
from torchrl_srl.experiments.export import BEST_PARAMETERS, RECORDS, export_folder
from torchrl_srl.experiments.grid import expand_grid, load_experiment
from torchrl_srl.experiments.manifest import read_manifest, write_manifest
from torchrl_srl.training import train


def _rl_grid(root, experiment_name: str, train_tracks=None):
    """(folder, runs): a smoke grid of ``rl`` runs of the experiment, its manifest written."""
    experiment = load_experiment(CONFIG_DIR, experiment_name)
    runs = expand_grid(
        CONFIG_DIR,
        experiment,
        seeds=1,
        budget="smoke",
        results_root=root,
        variants=["rl"],
        train_tracks=train_tracks,
    )
    folder = root / f"{experiment_name}-smoke"
    write_manifest(folder, root, experiment, runs, budget="smoke", seeds=1)
    return folder, runs


def test_export_copies_complete_runs_records_and_best_parameters_and_skips_the_rest(tmp_path):
    root, dest = tmp_path / "results", tmp_path / "git" / "fig3-smoke"
    folder, runs = _rl_grid(root, "fig3", ["track1", "track2"])
    done = root / runs[0].run_id
    cfg = load_config(
        "rl_torcs", "budget=smoke", "logger.progress_bar=false", "env.modalities=[track,car]"
    )
    train(cfg, done)
    (root / runs[1].run_id / "checkpoints").mkdir(parents=True)  # a run still going

    exported, pending = export_folder(folder, dest)

    assert exported == ["rl/track1/seed0"] and pending == ["rl/track2/seed0"]
    copied = dest / "rl" / "track1" / "seed0"
    assert sorted(p.name for p in copied.iterdir()) == sorted([*RECORDS, BEST_PARAMETERS])
    # The records as written, except where they named the run's directory on this machine.
    for name in ("episodes.jsonl", "eval.jsonl"):
        records = [json.loads(line) for line in (done / name).read_text().splitlines()]
        assert {r["run"] for r in records} == {str(done)}
        relocated = [json.loads(line) for line in (copied / name).read_text().splitlines()]
        assert relocated == [r | {"run": "rl/track1/seed0"} for r in records]
    config = OmegaConf.load(copied / "config.yaml")
    assert config.run_dir is None
    assert config == OmegaConf.merge(OmegaConf.load(done / "config.yaml"), {"run_dir": None})
    assert str(root) not in "".join((copied / name).read_text() for name in RECORDS)
    best = torch.load(copied / BEST_PARAMETERS, weights_only=False)
    latest = done / "checkpoints" / (done / "checkpoints" / "latest").read_text().strip()
    saved = torch.load(latest / "state.pt", weights_only=False)["best"]
    assert best["best_mean_reward"] == saved["best_mean_reward"]
    assert all(torch.equal(best["state"][k], v) for k, v in saved["state"].items())
    assert read_manifest(dest).runs == read_manifest(folder).runs
    assert export_folder(folder, dest) == ([], ["rl/track2/seed0"])  # nothing twice


def test_export_does_not_list_runs_already_exported_as_not_complete(tmp_path):
    # A campaign launched into scratch from a copy of the committed folder: the runs exported
    # earlier have no model.pt there, yet they are done, not "not complete yet".
    root, dest = tmp_path / "scratch", tmp_path / "git" / "fig3-smoke"
    folder, runs = _rl_grid(root, "fig3")
    earlier = dest / "rl" / "track1" / "seed0"
    earlier.mkdir(parents=True)
    (earlier / BEST_PARAMETERS).write_bytes(b"exported before")
    (root / runs[0].run_id).mkdir(parents=True)  # its scratch copy holds records only

    exported, pending = export_folder(folder, dest)

    assert exported == [] and pending == ["rl/track2/seed0", "rl/track3/seed0", "rl/track4/seed0"]
    assert (earlier / BEST_PARAMETERS).read_bytes() == b"exported before"


def test_a_shared_variants_run_is_exported_into_its_own_folder_once_and_named_there(tmp_path):
    # fig5's rl is fig3's: the fig5 manifest names its run ../fig3-smoke/rl/track1/seed0. Exported
    # through fig5 before fig5's own folder exists, it must still land in (or be found in) the
    # sibling fig3 folder, and its records name it as fig3's export does.
    root, git = tmp_path / "scratch", tmp_path / "git"
    folder, runs = _rl_grid(root, "fig5", ["track1", "track2"])
    assert read_manifest(folder).runs[0].dir == "../fig3-smoke/rl/track1/seed0"
    cfg = load_config(
        "rl_torcs", "budget=smoke", "logger.progress_bar=false", "env.modalities=[track,car]"
    )
    committed = git / "fig3-smoke" / "rl" / "track1" / "seed0"  # fig3's export made it before
    committed.mkdir(parents=True)
    (committed / BEST_PARAMETERS).write_bytes(b"exported before")
    (root / runs[0].run_id).mkdir(parents=True)
    (root / runs[0].run_id / "model.pt").write_bytes(b"a finished run in scratch")
    train(cfg, root / runs[1].run_id)

    exported, pending = export_folder(folder, git / "fig5-smoke")

    assert exported == ["../fig3-smoke/rl/track2/seed0"] and pending == []
    assert (committed / BEST_PARAMETERS).read_bytes() == b"exported before"  # not redone
    copied = git / "fig3-smoke" / "rl" / "track2" / "seed0"
    records = [json.loads(line) for line in (copied / "eval.jsonl").read_text().splitlines()]
    assert {r["run"] for r in records} == {"rl/track2/seed0"}
