import json

import pytest

from torchrl_srl.training.loop import train

VECTOR_ONLY = "env.modalities=[track,car]"


@pytest.mark.parametrize("recipe", ["rl_torcs", "sim_torcs", "alt_torcs"])
def test_each_method_runs_the_whole_pipeline_on_the_smoke_budget(recipe, smoke_config, tmp_path):
    cfg = smoke_config(recipe)
    result = train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    assert (tmp_path / "config.yaml").exists()
    assert list((tmp_path / "tb").glob("events.out.tfevents.*"))
    assert (tmp_path / "checkpoints" / "latest").exists()
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert {e["track"] for e in evals} == {"track2", "track3", "track4"}
    episodes = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert json.loads(episodes[0])["episode"] == 0


def test_update_count_follows_reuse_times_new_data_over_batch_size(smoke_config, tmp_path):
    cfg = smoke_config("rl_torcs", VECTOR_ONLY, "buffer.sample_reuse=4", "buffer.min_size=40")
    result = train(cfg, run_dir=tmp_path)
    # Updates start once min_size transitions are stored: K * (N - min_size) / k of them.
    assert result["num_updates"] == 4 * (cfg.total_steps - 40) // 16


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
