"""A run's best parameters, evaluated again from its run directory or its committed export."""

import json
from pathlib import Path

import pytest

from tests.training.conftest import load_config
from torchrl_srl.diagnostics.__main__ import main as diagnose_main
from torchrl_srl.experiments.evaluate import evaluate_run, main
from torchrl_srl.experiments.export import export_run
from torchrl_srl.training import train

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "fig3-short"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(run directory, its export): the export has no checkpoints, only best_parameters.pt."""
    run_dir, exported = tmp_path_factory.mktemp("run"), tmp_path_factory.mktemp("git") / "run"
    cfg = load_config(
        "rl_torcs", "budget=smoke", "logger.progress_bar=false", "env.modalities=[track,car]"
    )
    train(cfg, run_dir)
    export_run(run_dir, exported)
    return run_dir, exported


def test_an_exported_run_evaluates_as_its_run_directory_does(runs):
    run_dir, exported = runs
    from_checkpoint = evaluate_run(run_dir, steps=40)
    assert list(from_checkpoint) == ["track1", "track2", "track3", "track4"]  # train first
    assert evaluate_run(exported, steps=40) == from_checkpoint


def test_the_command_line_prints_a_row_per_track_and_names_what_it_ran(runs, capsys):
    main([str(runs[1]), "--tracks", "track3", "track1", "--steps", "30"])
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[:2]] == ["track3", "track1"]
    assert lines[1].split()[1] == "(train)" and lines[0].endswith("reward/step")
    assert lines[-1] == (
        "evaluate: rl trained on track1, best parameters, 30 steps a track, seed 0"
    )
    main([str(runs[1]), "--tracks", "track2", "--steps", "30", "--json"])
    (line,) = capsys.readouterr().out.splitlines()
    assert json.loads(line).keys() == {"track", "mean_reward", "steps"}


def test_the_diagnostics_command_reads_an_exported_run_too(runs, capsys):
    diagnose_main([str(runs[1]), "--json", "--steps", "20"])
    tracks = [json.loads(line)["track"] for line in capsys.readouterr().out.splitlines()]
    assert tracks == ["track2", "track3", "track4"]


def test_an_export_has_no_final_model_and_says_so(runs):
    with pytest.raises(FileNotFoundError, match=r"no final model .*model\.pt"):
        evaluate_run(runs[1], parameters="final", steps=10)


def test_a_directory_without_parameters_names_both_places_it_looked(runs, tmp_path):
    (tmp_path / "config.yaml").write_bytes((runs[1] / "config.yaml").read_bytes())
    with pytest.raises(FileNotFoundError, match=r"checkpoints/ or an exported best_parameters"):
        evaluate_run(tmp_path, steps=10)


@pytest.mark.parametrize("steps", ["0", "-3"])
def test_steps_below_one_is_refused_naming_the_value(runs, steps, capsys):
    with pytest.raises(SystemExit):
        main([str(runs[1]), "--steps", steps])
    assert f"--steps must be >= 1, got {steps}" in capsys.readouterr().err


def test_a_committed_pixel_run_drives_its_test_track_as_recorded():
    # alt trained on track1, seed 0: 17.1 reward/step on track4 at its last evaluation; the
    # same network with fresh initial parameters scores about -1.4 there.
    run = COMMITTED / "alt" / "track1" / "seed0"
    recorded = [json.loads(line) for line in (run / "eval.jsonl").read_text().splitlines()]
    last = max(r["env_steps"] for r in recorded)
    (expected,) = [r for r in recorded if r["env_steps"] == last and r["track"] == "track4"]
    assert expected["mean_reward"] > 15
    assert evaluate_run(run, ["track4"], steps=500)["track4"] > 10


@pytest.mark.torcs
def test_a_committed_torcs_run_drives_its_test_track_in_real_torcs():
    # alt trained on g-track-1, seed 0 (no camera): 29.8 reward/step on e-track-4 at its last
    # evaluation; its first training episodes, random actions, averaged 0.3-0.5.
    run = COMMITTED.parent / "fig3-torcs-40k" / "alt" / "g-track-1" / "seed0"
    assert evaluate_run(run, ["e-track-4"], steps=300)["e-track-4"] > 10
