import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.training.conftest import load_config
from torchrl_srl.training.loop import train
from torchrl_srl.training.pretraining import pretrain_and_train
from torchrl_srl.training.resume import check_resumable, resumed_config, trim_records

ROOT = Path(__file__).resolve().parents[2]
OVERRIDES = [
    "budget=smoke",
    "logger.progress_bar=false",
    "env.modalities=[track,car]",
    "checkpoint.interval_steps=300",
]
TOTAL_STEPS = 1500


def _run(*args: str, cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, str(ROOT / "recipes" / "rl_torcs.py"), *args],
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _checkpoint(run_dir: Path) -> Path:
    return run_dir / "checkpoints" / (run_dir / "checkpoints" / "latest").read_text().strip()


def _final_state(run_dir: Path):
    return torch.load(_checkpoint(run_dir) / "state.pt", weights_only=False)


def _replay_actions(run_dir: Path) -> torch.Tensor:
    capacity = OmegaConf.load(run_dir / "config.yaml").buffer.capacity
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity))
    buffer.loads(_checkpoint(run_dir) / "replay_buffer")
    return buffer.storage[: len(buffer)]["action"]


def _records(run_dir: Path, name: str) -> list[dict]:
    """The records without their run directory; a last line still being written is left out."""
    records = []
    for line in (run_dir / name).read_text().splitlines(keepends=True):
        if line.endswith("\n"):
            records.append({k: v for k, v in json.loads(line).items() if k != "run"})
    return records


def _tensorboard_steps(run_dir: Path, tag: str) -> list[int]:
    events = EventAccumulator(str(run_dir / "tb"))  # honours purge_step, as TensorBoard does
    events.Reload()
    return [event.step for event in events.Scalars(tag)]


@pytest.mark.slow
def test_a_run_killed_after_a_checkpoint_resumes_from_it_recording_each_episode_once(tmp_path):
    reference_dir, killed_dir = tmp_path / "reference", tmp_path / "killed"
    reference = _run(
        *OVERRIDES, f"total_steps={TOTAL_STEPS}", f"run_dir={reference_dir}", cwd=tmp_path
    )

    # A shorter budget, extended on resume.
    victim = _run(*OVERRIDES, "total_steps=1200", f"run_dir={killed_dir}", cwd=tmp_path)
    deadline = time.monotonic() + 120
    # Killed once it has recorded an episode after its first checkpoint: those must not count.
    while True:
        assert victim.poll() is None, victim.stdout.read()
        assert time.monotonic() < deadline, "no episode after a checkpoint within 120 s"
        if (killed_dir / "checkpoints" / "latest").exists():
            checkpoint_step = _final_state(killed_dir)["counters"]["env_steps"]
            if _records(killed_dir, "episodes.jsonl")[-1]["env_steps"] > checkpoint_step:
                break
        time.sleep(0.02)
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    saved_actions = _replay_actions(killed_dir)
    before_kill = _records(killed_dir, "episodes.jsonl")
    assert 0 < checkpoint_step < TOTAL_STEPS

    resumed = _run(f"resume={killed_dir}", f"total_steps={TOTAL_STEPS}", cwd=tmp_path)
    output = resumed.communicate(timeout=300)[0]
    assert resumed.returncode == 0, output
    assert f"resumed at {checkpoint_step} env steps" in output
    assert reference.wait(timeout=300) == 0, reference.stdout.read()

    final, expected = _final_state(killed_dir), _final_state(reference_dir)
    assert final["counters"]["env_steps"] == expected["counters"]["env_steps"] == TOTAL_STEPS
    assert final["updater"]["num_updates"] == expected["updater"]["num_updates"]
    # The transitions collected before the kill are still the first ones in the replay.
    assert torch.equal(_replay_actions(killed_dir)[: len(saved_actions)], saved_actions)

    # The episodes the killed process recorded after its checkpoint were dropped, and the resumed
    # process went on as the uninterrupted run did: the same episodes, rewards and evaluations.
    episodes = _records(killed_dir, "episodes.jsonl")
    assert [e["episode"] for e in episodes] == list(range(len(episodes)))
    assert len(before_kill) > len([e for e in before_kill if e["env_steps"] <= checkpoint_step])
    assert episodes == _records(reference_dir, "episodes.jsonl")
    assert _records(killed_dir, "eval.jsonl") == _records(reference_dir, "eval.jsonl")
    tb_steps = _tensorboard_steps(killed_dir, "train/episode_mean_reward")
    assert tb_steps == [e["env_steps"] for e in episodes]
    assert (killed_dir / "model.pt").exists()
    assert OmegaConf.load(killed_dir / "config.yaml").total_steps == TOTAL_STEPS
    # Hydra's files went into the run directories, not a directory of their own.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["killed", "reference"]


def _saved_run(tmp_path: Path, *overrides: str) -> Path:
    cfg = load_config("rl_torcs", "budget=smoke", *overrides)
    OmegaConf.save(cfg, tmp_path / "config.yaml", resolve=True)
    return tmp_path


def test_resume_keeps_the_saved_config_and_applies_the_overrides_it_allows(tmp_path):
    run_dir = _saved_run(tmp_path, "rl.gamma=0.9")
    overrides = [f"resume={run_dir}", "total_steps=5000", "logger.progress_bar=false"]
    cfg = resumed_config(load_config("rl_torcs", *overrides), overrides)
    assert (cfg.rl.gamma, cfg.total_steps, cfg.logger.progress_bar) == (0.9, 5000, False)
    assert cfg.buffer.min_size == 64  # budget=smoke's, kept although not repeated
    check_resumable(OmegaConf.load(run_dir / "config.yaml"), cfg)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["rl.gamma=0.5"], "resume cannot change rl.gamma: the run has 0.95, got 0.5"),
        (["budget=full"], "resume cannot change buffer.capacity: the run has 2000, got 20000"),
        (["+extra=1"], "resume cannot change extra: the run has no such key, got 1"),
        # What the evaluations measure is the experiment, too.
        (["eval.steps=7"], "resume cannot change eval.steps: the run has 50, got 7"),
        (["eval.interval_steps=100"], "resume cannot change eval.interval_steps: the run has"),
        (["eval.epsilon=0.5"], "resume cannot change eval.epsilon: the run has 0.05, got 0.5"),
        (["~rl.gamma"], "resume cannot delete rl.gamma"),
    ],
)
def test_resume_refuses_a_change_to_the_experiment_naming_key_and_values(
    tmp_path, overrides, message
):
    run_dir = _saved_run(tmp_path)
    overrides = [f"resume={run_dir}", *overrides]
    with pytest.raises(ValueError, match=message.replace("(", r"\(")) as error:
        cfg = resumed_config(load_config("rl_torcs", *overrides), overrides, ["budget"])
        check_resumable(OmegaConf.load(run_dir / "config.yaml"), cfg)
    assert message in str(error.value)


def test_resume_accepts_the_original_command_repeated(tmp_path):
    run_dir = _saved_run(tmp_path, "env.modalities=[track,car]")
    overrides = ["budget=smoke", "env.modalities=[track,car]", f"resume={run_dir}"]
    cfg = resumed_config(load_config("rl_torcs", *overrides), overrides, ["budget"])
    check_resumable(OmegaConf.load(run_dir / "config.yaml"), cfg)
    assert list(cfg.env.modalities) == ["track", "car"]


def test_resume_refuses_a_run_dir_other_than_the_resumed_one(tmp_path):
    run_dir = _saved_run(tmp_path)
    overrides = [f"resume={run_dir}", f"run_dir={tmp_path / 'elsewhere'}"]
    cfg = resumed_config(load_config("rl_torcs", *overrides), overrides)
    with pytest.raises(ValueError, match="differs from resume"):
        check_resumable(OmegaConf.load(run_dir / "config.yaml"), cfg)


def test_a_damaged_record_stops_the_resume_naming_its_file_and_line(tmp_path):
    lines = [json.dumps({"env_steps": s}) for s in (100, 200)]
    (tmp_path / "eval.jsonl").write_text(f'{lines[0]}\n{{"env_st garbage\n{lines[1]}\n')
    with pytest.raises(ValueError, match=r"eval.jsonl, line 2: a damaged record"):
        trim_records(tmp_path, 300)
    assert (tmp_path / "eval.jsonl").read_text().count("\n") == 3  # left as it was


def test_trimming_drops_records_after_the_checkpoint_and_a_half_written_line(tmp_path):
    lines = [json.dumps({"env_steps": s, "episode": i}) for i, s in enumerate([100, 300, 301])]
    (tmp_path / "episodes.jsonl").write_text("\n".join(lines) + '\n{"env_st')
    trim_records(tmp_path, 300)
    assert (tmp_path / "episodes.jsonl").read_text() == "\n".join(lines[:2]) + "\n"


@pytest.mark.slow
def test_sigterm_stops_the_run_with_a_checkpoint_and_the_resume_command(tmp_path):
    # SIGINT takes the same path (test_interrupts.py).
    stop_signal = signal.SIGTERM
    run_dir = tmp_path / "run"
    # No checkpoint by steps before the end: only the signal's checkpoint can be resumed from.
    args = [*OVERRIDES, "total_steps=3000", "checkpoint.interval_steps=10000"]
    victim = _run(*args, f"run_dir={run_dir}", cwd=tmp_path)
    deadline = time.monotonic() + 120
    while not (run_dir / "episodes.jsonl").exists() or not _records(run_dir, "episodes.jsonl"):
        assert victim.poll() is None, victim.stdout.read()
        assert time.monotonic() < deadline, "no episode within 120 s"
        time.sleep(0.02)
    victim.send_signal(stop_signal)
    output = victim.communicate(timeout=120)[0]
    assert victim.returncode == 128 + stop_signal, output
    assert "Traceback" not in output
    assert f"continue with: {sys.executable} " in output and f"resume={run_dir}" in output
    stopped_at = _final_state(run_dir)["counters"]["env_steps"]
    assert _records(run_dir, "episodes.jsonl")[-1]["env_steps"] == stopped_at < 3000
    assert not (run_dir / "model.pt").exists()  # the run is not complete

    resumed = _run(f"resume={run_dir}", f"total_steps={stopped_at + 150}", cwd=tmp_path)
    output = resumed.communicate(timeout=300)[0]
    assert resumed.returncode == 0, output
    assert f"resumed at {stopped_at} env steps" in output
    episodes = _records(run_dir, "episodes.jsonl")
    assert [e["episode"] for e in episodes] == list(range(len(episodes)))
    assert (run_dir / "model.pt").exists()


def test_checkpoints_are_also_written_by_wall_clock_time(smoke_config, tmp_path):
    cfg = smoke_config(
        "rl_torcs",
        "env.modalities=[track,car]",
        "total_steps=300",
        "checkpoint.interval_steps=10000",
        "checkpoint.interval_minutes=1e-9",  # due after every chunk
    )
    train(cfg, run_dir=tmp_path)
    steps = sorted(
        int(p.name.removeprefix("step_")) for p in (tmp_path / "checkpoints").glob("step_*")
    )
    # The final one, and the one kept before it: written by time, at no multiple of the interval.
    assert len(steps) == 2 and 0 < steps[0] < steps[1] == 300


@pytest.mark.slow
def test_a_pretraining_run_resumes_its_stages_in_their_directories(smoke_config, tmp_path):
    cfg = smoke_config("pretrain_torcs", "env.modalities=[track,car]", "method=rl")
    pretrain_and_train(cfg, run_dir=tmp_path)
    collected = (tmp_path / "collect" / "episodes.jsonl").read_text()
    extended = OmegaConf.merge(cfg, {"resume": str(tmp_path), "total_steps": cfg.total_steps + 100})
    result = pretrain_and_train(extended, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps + 100
    assert (tmp_path / "collect" / "episodes.jsonl").read_text() == collected
    episodes = _records(tmp_path / "train", "episodes.jsonl")
    assert [e["episode"] for e in episodes] == list(range(len(episodes)))


@pytest.mark.parametrize(
    ("recipe", "extra"),
    [
        ("rl_torcs", []),
        pytest.param("alt_torcs", [], marks=pytest.mark.slow),
        pytest.param("sim_torcs", [], marks=pytest.mark.slow),
        # The dynamic c_i go on from the checkpoint's averages, not from a new calibration.
        (
            "sim_torcs",
            ["srl.coefs=dynamic", "srl.dynamic.refresh_updates=4", "srl.dynamic.horizon_updates=8"],
        ),
    ],
)
def test_a_run_cut_back_to_a_checkpoint_resumes_bit_identically(
    recipe, extra, smoke_config, tmp_path
):
    # Checkpoints at the first chunk past 300 steps and at the end (both kept).
    cfg = smoke_config(recipe, "env.modalities=[track,car]", "total_steps=550", *extra)
    reference = tmp_path / "reference"
    train(cfg, run_dir=reference)
    # As if killed after the checkpoint: its records and TensorBoard events go on past it.
    cut = tmp_path / "cut"
    shutil.copytree(reference, cut)
    first, last = sorted((cut / "checkpoints").glob("step_*"))
    shutil.rmtree(last)
    (cut / "checkpoints" / "latest").write_text(first.name)
    (cut / "model.pt").unlink()

    train(OmegaConf.merge(OmegaConf.load(cut / "config.yaml"), {"resume": str(cut)}), cut)
    for name in ("episodes.jsonl", "eval.jsonl"):
        assert _records(cut, name) == _records(reference, name), name
    # TensorBoard shows each episode once: the events the cut run had after its checkpoint are
    # purged, their repetitions kept.
    steps = [e["env_steps"] for e in _records(cut, "episodes.jsonl")]
    assert _tensorboard_steps(cut, "train/episode_mean_reward") == steps
    resumed, expected = _final_state(cut), _final_state(reference)
    for name, value in expected["updater"]["model"].items():
        assert torch.equal(resumed["updater"]["model"][name], value), name
    assert torch.equal(resumed["rng"]["torch"], expected["rng"]["torch"])
    assert (cut / "model.pt").exists()


def test_a_damaged_newest_checkpoint_is_skipped_and_the_run_resumes_bit_identically(
    smoke_config, tmp_path, caplog
):
    cfg = smoke_config("rl_torcs", "env.modalities=[track,car]", "total_steps=550")
    reference = tmp_path / "reference"
    train(cfg, run_dir=reference)
    # As if the disk cut the newest checkpoint's replay short and garbled the pointer.
    damaged = tmp_path / "damaged"
    shutil.copytree(reference, damaged)
    first, last = sorted((damaged / "checkpoints").glob("step_*"))
    memmap = max((last / "replay_buffer").rglob("*.memmap"), key=lambda p: p.stat().st_size)
    memmap.write_bytes(memmap.read_bytes()[:1000])
    (damaged / "checkpoints" / "latest").write_text("garbage")

    with caplog.at_level(logging.INFO):
        train(OmegaConf.merge(cfg, {"resume": str(damaged)}), damaged)
    step = int(first.name.removeprefix("step_"))
    assert f"skipping checkpoint {last}: " in caplog.text
    assert f"resumed at {step} env steps" in caplog.text
    for name in ("episodes.jsonl", "eval.jsonl"):
        assert _records(damaged, name) == _records(reference, name), name
    assert sorted(p.name for p in (damaged / "checkpoints").glob("step_*")) == [
        first.name,
        last.name,
    ]


@pytest.mark.parametrize("recipe", ["rl_torcs", pytest.param("alt_torcs", marks=pytest.mark.slow)])
def test_a_run_killed_before_its_first_checkpoint_starts_over_as_the_seeds_run(
    recipe, smoke_config, tmp_path
):
    cfg = smoke_config(recipe, "env.modalities=[track,car]", "total_steps=400")
    reference = tmp_path / "reference"
    train(cfg, run_dir=reference)
    # As if killed before its first checkpoint: records, events and config, no checkpoint.
    killed = tmp_path / "killed"
    shutil.copytree(reference, killed)
    shutil.rmtree(killed / "checkpoints")
    (killed / "model.pt").unlink()

    train(OmegaConf.merge(cfg, {"resume": str(killed)}), killed)
    for name in ("episodes.jsonl", "eval.jsonl"):
        assert _records(killed, name) == _records(reference, name), name
