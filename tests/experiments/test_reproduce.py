"""recipes/reproduce.py end to end: a small grid through Hydra's launcher plugins, then the
report on it. The runs are real recipe runs at a budget of a few seconds."""

import datetime
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from tests.experiments.conftest import CONFIG_DIR
from torchrl_srl.experiments.coefs import load_coefs_table, table_sha256

REPO = Path(__file__).resolve().parents[2]
# A budget this test adds to the config search path: the whole pipeline in a few seconds.
TINY_BUDGET = """# @package _global_
total_steps: 120
collector: {init_random_steps: 40}
buffer: {min_size: 32, sample_reuse: 1, capacity: 500}
eval: {interval_steps: 60, steps: 10}
checkpoint: {interval_steps: 60}
env: {max_episode_steps: 60, modalities: [track, car]}
rl: {target_update_interval: 20}
srl: {alt_phase_updates: 8}
pretrain: {collect_steps: 80, sample_reuse: 1}
logger: {progress_bar: false}
"""


def _reproduce(tmp_path, *overrides):
    (tmp_path / "config" / "budget").mkdir(parents=True, exist_ok=True)
    (tmp_path / "config" / "budget" / "tiny.yaml").write_text(TINY_BUDGET)
    command = [
        sys.executable,
        "recipes/reproduce.py",
        "budget=tiny",
        f"results_root={tmp_path / 'results'}",
        f"hydra.searchpath=[file://{tmp_path / 'config'}]",
        *overrides,
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)


def _report(folder):
    command = [sys.executable, "-m", "torchrl_srl.experiments.report", str(folder)]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True)


@pytest.mark.slow
def test_a_grid_through_joblib_then_its_report_and_a_relaunch_skips_it(tmp_path):
    grid = ("experiment=fig3", "variants=[rl]", "seeds=2", "hydra/launcher=joblib")
    launched = _reproduce(tmp_path, *grid)
    assert launched.returncode == 0, launched.stderr[-3000:]
    folder = tmp_path / "results" / "fig3-tiny"
    assert len(list(folder.glob("rl/track*/seed*/model.pt"))) == 8
    reported = _report(folder)
    assert reported.returncode == 0, reported.stderr[-3000:]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["runs"] == 8 and summary["total_steps"] == 120
    assert (folder / "fig3.png").exists() and (folder / "table1.md").exists()
    again = _reproduce(tmp_path, *grid)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "8 runs, 8 complete, 0 to launch" in again.stdout + again.stderr


@pytest.mark.slow
def test_the_cluster_launcher_runs_the_same_jobs_with_submitits_local_executor(tmp_path):
    launched = _reproduce(
        tmp_path,
        "experiment=fig3",
        "variants=[sim]",
        "train_tracks=[track1]",
        "seeds=1",
        "modalities=[track,car]",
        "hydra/launcher=submitit_local",
        "hydra.launcher.timeout_min=10",
    )
    assert launched.returncode == 0, launched.stderr[-3000:]
    folder = tmp_path / "results" / "fig3-tiny"
    run = folder / "sim" / "track1" / "seed0"
    assert (run / "model.pt").exists()
    # The run and the folder record the setting's c_i table: its name and hash.
    table = load_coefs_table(CONFIG_DIR, "procedural_track_car")
    recorded = OmegaConf.load(run / "config.yaml").srl
    expected = {"name": "procedural_track_car", "sha256": table_sha256(table)}
    assert OmegaConf.to_container(recorded.coefs_table) == expected
    assert dict(recorded.coefs) == dict(table.coefs)
    manifest = OmegaConf.load(folder / "experiment.yaml")
    assert OmegaConf.to_container(manifest.coefs_table) == expected


def test_a_setting_without_its_c_i_table_stops_in_one_line_before_writing_anything(tmp_path):
    launched = _reproduce(tmp_path, "experiment=fig3", "tracks=torcs", "modalities=[pixels,car]")
    assert launched.returncode != 0
    assert "no c_i table" in launched.stderr
    assert "calibrate --tracks torcs --modalities pixels,car" in launched.stderr
    # Hydra has made its launch log directory; no grid folder, no run
    assert not (tmp_path / "results" / "fig3-torcs-tiny").exists()


def test_an_unknown_experiment_lists_the_known_ones(tmp_path):
    launched = _reproduce(tmp_path, "experiment=fig9")
    assert launched.returncode != 0
    assert "fig9" in launched.stderr and "fig3" in launched.stderr and "fig6" in launched.stderr


def test_stop_by_starts_no_run_that_would_end_after_it_and_rejects_a_bad_time(tmp_path):
    grid = ("experiment=fig3", "variants=[rl]", "train_tracks=[track1]", "seeds=1")
    late = _reproduce(tmp_path, *grid, "stop_by=2000-01-01T00:00", "run_minutes=1")
    assert late.returncode == 0, late.stderr[-3000:]
    assert "1 runs not started: they would end after stop_by=2000-01-01T00:00" in (
        late.stdout + late.stderr
    )
    assert not (tmp_path / "results" / "fig3-tiny" / "rl" / "track1" / "seed0").exists()
    bad = _reproduce(tmp_path, *grid, "stop_by=noon", "run_minutes=1")
    assert bad.returncode != 0
    assert "stop_by='noon': expected a local time as HH:MM or YYYY-MM-DDTHH:MM" in bad.stderr


def test_a_run_starts_only_if_run_minutes_from_now_is_before_stop_by():
    from omegaconf import OmegaConf

    from torchrl_srl.experiments.launch import too_late_to_start

    now = datetime.datetime(2026, 12, 17, 21, 0)
    at = OmegaConf.create({"stop_by": "2026-12-17T22:00", "run_minutes": 50})
    assert not too_late_to_start(at, now)
    assert too_late_to_start(at, now + datetime.timedelta(minutes=11))
    today = OmegaConf.create({"stop_by": "23:30", "run_minutes": 30})
    assert too_late_to_start(
        today, datetime.datetime.combine(datetime.date.today(), datetime.time(23, 1))
    )
    assert not too_late_to_start(OmegaConf.create({"stop_by": None, "run_minutes": None}), now)
    with pytest.raises(ValueError, match=r"stop_by needs run_minutes.*got run_minutes=None"):
        too_late_to_start(OmegaConf.create({"stop_by": "23:30", "run_minutes": None}), now)


def test_a_launch_skips_a_run_another_trainer_holds_naming_it(tmp_path):
    run = tmp_path / "results" / "fig3-tiny" / "rl" / "track1" / "seed0"
    hold = "import sys, time\nfrom torchrl_srl.run_lock import RunLock\n"
    hold += "with RunLock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(120)\n"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    holder = subprocess.Popen(
        [sys.executable, "-c", hold, str(run)], env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline() == "held\n"
        grid = ("experiment=fig3", "variants=[rl]", "train_tracks=[track1]", "seeds=1")
        launched = _reproduce(tmp_path, *grid)
    finally:
        holder.kill()
        holder.wait()
    assert launched.returncode == 0, launched.stderr[-3000:]
    skipped = f"skipping fig3-tiny/rl/track1/seed0: it is being trained by pid {holder.pid} on "
    assert skipped in launched.stdout + launched.stderr
    assert sorted(p.name for p in run.iterdir()) == ["trainer.lock"]
