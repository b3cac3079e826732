import json
from pathlib import Path

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.training.spies import record_evaluations, record_rendered_frames, record_updaters
from torchrl_srl.training import agent
from torchrl_srl.training.loop import train

VECTOR_ONLY = "env.modalities=[track,car]"


SRL_HEADS = ("decoders.", "reward_head.", "forward_head.", "inverse_head.")


def changed(initial, final, prefixes) -> dict[str, bool]:
    """Per prefix: whether every parameter under it moved from ``initial`` to ``final``."""
    return {
        prefix: all(
            not torch.equal(final[k], v) for k, v in initial.items() if k.startswith(prefix)
        )
        for prefix in prefixes
    }


def latest_checkpoint(run_dir: Path) -> Path:
    return run_dir / "checkpoints" / (run_dir / "checkpoints" / "latest").read_text().strip()


@pytest.mark.parametrize("recipe", ["rl_torcs", "sim_torcs", "alt_torcs"])
def test_each_method_runs_the_whole_pipeline_on_the_smoke_budget(
    recipe, smoke_config, tmp_path, monkeypatch
):
    updaters = record_updaters(monkeypatch)
    evaluated = record_evaluations(monkeypatch)
    rendered = record_rendered_frames(monkeypatch)
    cfg = smoke_config(recipe)
    result = train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    assert (tmp_path / "config.yaml").exists()
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert {e["track"] for e in evals} == {"track2", "track3", "track4"}
    episodes = [json.loads(line) for line in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    assert episodes[0]["episode"] == 0

    # What tells the methods apart: the loss entries they optimised, the heads that learned
    # and the number of updates (alt runs an SRL and an RL update per scheduled update).
    (updater,) = updaters
    terms = {f"loss_{t}" for t in cfg.srl.terms} | {f"raw_{t}" for t in cfg.srl.terms}
    method = cfg.method
    expected_losses = {"rl": set(), "sim": terms, "alt": terms | {"loss_qfix"}}[method]
    assert updater.loss_names == {"loss_rl"} | expected_losses
    final = torch.load(tmp_path / "model.pt", weights_only=True)
    learned = changed(updater.initial_state, final, ("encoder.", "q_head.", *SRL_HEADS))
    assert learned == {"encoder.": True, "q_head.": True} | {
        head: method != "rl" for head in SRL_HEADS
    }
    scheduled = (
        cfg.buffer.sample_reuse * (cfg.total_steps - cfg.buffer.min_size) // cfg.buffer.batch_size
    )
    assert result["num_updates"] == (2 if method == "alt" else 1) * scheduled

    # The checkpoint holds the learning state as it was at the end, schedule and best included.
    checkpoint = latest_checkpoint(tmp_path)
    state = torch.load(checkpoint / "state.pt", weights_only=False)
    assert state["updater"]["num_updates"] == result["num_updates"]
    owed = (
        cfg.buffer.sample_reuse * (cfg.total_steps - cfg.buffer.min_size) / cfg.buffer.batch_size
        - scheduled
    )
    assert state["schedule"] == {"owed": pytest.approx(owed)}
    best = state["best"]
    assert best["best_mean_reward"] == max(e["mean_reward"] for e in episodes)

    # The last evaluation ran the best episode's parameters, not the final ones.
    assert [e["best_train_mean_reward"] for e in evals[-3:]] == [best["best_mean_reward"]] * 3
    assert evaluated[-1].keys() == best["state"].keys() == final.keys()
    assert all(torch.equal(evaluated[-1][k], v) for k, v in best["state"].items())
    assert not all(torch.equal(final[k], v) for k, v in best["state"].items())

    # Replay holds the frames the cameras rendered, each pixel observation one of them.
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(cfg.buffer.capacity))
    replay.loads(checkpoint / "replay_buffer")
    stored = replay.storage[: len(replay)]
    assert len(replay) == cfg.total_steps
    for key in ("pixels", ("next", "pixels")):
        frames = [frame.numpy().tobytes() for frame in stored[key]]
        assert set(frames) <= rendered, key
        assert len(set(frames)) > len(frames) // 2, key  # the car moved: frames differ


def test_update_count_follows_reuse_times_new_data_over_batch_size(smoke_config, tmp_path):
    cfg = smoke_config("rl_torcs", VECTOR_ONLY, "buffer.sample_reuse=4", "buffer.min_size=40")
    result = train(cfg, run_dir=tmp_path)
    # Updates start once min_size transitions are stored: K * (N - min_size) / k of them.
    assert result["num_updates"] == 4 * (cfg.total_steps - 40) // cfg.buffer.batch_size


@pytest.mark.parametrize("shift", [0, 3])
def test_random_shift_shifts_every_update_batch_and_nothing_else(
    shift, smoke_config, tmp_path, monkeypatch
):
    shifted = []  # the leading shape of each batch of frames shifted

    class Recorded(agent.RandomShift):
        def _apply_transform(self, images):
            shifted.append(images.shape[:-3])
            return super()._apply_transform(images)

    monkeypatch.setattr(agent, "RandomShift", Recorded)
    cfg = smoke_config("rl_torcs", "buffer.sample_reuse=2", f"buffer.random_shift={shift}")
    result = train(cfg, run_dir=tmp_path)
    assert result["num_updates"] > 0
    if not shift:  # the paper's setting: no transform at all
        assert shifted == []
        return
    # The pixels and the next pixels of each update's batch; the diagnostics' sample of stored
    # frames is not among them.
    assert shifted == [(cfg.buffer.batch_size,)] * (2 * result["num_updates"])


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("method=dqn", "unknown method 'dqn'"),
        ("buffer.sample_reuse=-1", "buffer.sample_reuse"),
        ("env.train_track=track9", "track9"),
        ("env.backend=carla", "carla"),
        ("srl.coefs=sometimes", "srl.coefs"),
        ("rl.reward_scale=0", "rl.reward_scale"),
    ],
)
def test_bad_config_values_fail_fast_and_name_the_value(override, named, smoke_config, tmp_path):
    cfg = smoke_config("alt_torcs", override)
    with pytest.raises(ValueError, match=named):
        train(cfg, run_dir=tmp_path)
    assert not (tmp_path / "episodes.jsonl").exists()  # nothing was collected


@pytest.mark.torcs
def test_alt_runs_the_whole_pipeline_on_real_torcs(smoke_config, tmp_path):
    cfg = smoke_config("alt_torcs", "tracks=torcs", VECTOR_ONLY)
    result = train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert {e["track"] for e in evals} == {"e-track-2", "e-track-3", "e-track-4"}


def test_a_run_says_at_its_start_which_simulator_tracks_and_sensors_it_uses(
    smoke_config, tmp_path, caplog
):
    cfg = smoke_config("rl_torcs", VECTOR_ONLY, "total_steps=100", "eval.steps=10")
    with caplog.at_level("INFO", logger="torchrl_srl.training.run"):
        train(cfg, run_dir=tmp_path)
    assert (
        "rl on the procedural stand-in: train on track1, test on track2, track3, track4, "
        "sensors track+car" in caplog.text
    )
