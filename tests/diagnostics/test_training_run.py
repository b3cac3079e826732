import json

import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from tests.diagnostics.schema import FIGURES, RECORD
from tests.training.conftest import load_config
from torchrl_srl.diagnostics.__main__ import main
from torchrl_srl.training.loop import train


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    cfg = load_config(
        "rl_torcs",
        "budget=smoke",
        "logger.progress_bar=false",
        "env.modalities=[track,car]",
        "total_steps=300",
        "eval.interval_steps=200",  # evaluations at 200 and 300 steps
    )
    train(cfg, run_dir=run_dir)
    return run_dir


def test_every_evaluation_record_carries_its_track_s_flat_diagnostics(run_dir):
    records = [json.loads(line) for line in (run_dir / "eval.jsonl").read_text().splitlines()]
    assert len(records) == 2 * 3  # two evaluations, three test tracks
    for record in records:
        assert set(record["diagnostics"]) == RECORD
        assert all(isinstance(v, float) for v in record["diagnostics"].values())
        assert 0 <= record["diagnostics"]["knn_mse"] < float("inf")
    by_step = {}
    for record in records:
        by_step.setdefault(record["env_steps"], []).append(record["diagnostics"])
    for same_evaluation in by_step.values():  # the training track's figures, repeated
        assert len({d["train/knn_mse"] for d in same_evaluation}) == 1


def test_tensorboard_gets_every_track_s_figures_the_training_track_s_included(run_dir):
    events = EventAccumulator(str(run_dir / "tb")).Reload()
    tags = set(events.Tags()["scalars"])
    for track in ("track1", "track2", "track3", "track4"):
        assert {f"eval/{track}/{name}" for name in FIGURES} <= tags


def test_the_command_line_diagnoses_a_saved_run(run_dir, capsys):
    main([str(run_dir), "--json", "--steps", "20"])
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["track"] for line in lines] == ["track2", "track3", "track4"]
    assert all(set(line["diagnostics"]) == RECORD for line in lines)
    main([str(run_dir), "--parameters", "final", "--steps", "20"])
    table = capsys.readouterr().out.splitlines()
    assert table[0].split() == ["track1", "(train)", "track2", "track3", "track4"]
    assert [row.split()[0] for row in table[1:]] == list(FIGURES)


def test_the_command_line_refuses_a_directory_that_is_no_run(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no config\.yaml"):
        main([str(tmp_path)])


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_a_bad_diagnostics_sample_size_fails_before_collecting(bad, tmp_path):
    cfg = load_config("rl_torcs", "budget=smoke", f"eval.diagnostics_samples={bad}")
    with pytest.raises(
        ValueError, match=f"eval.diagnostics_samples must be an int >= 0, got {bad}"
    ):
        train(cfg, run_dir=tmp_path)
    assert not (tmp_path / "episodes.jsonl").exists()
