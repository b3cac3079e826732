import json

import pytest
import torch

from tests.training.spies import record_updaters
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.pretraining import pretrain_and_train

VECTOR_ONLY = "env.modalities=[track,car]"
SRL_HEADS = ("decoders.", "reward_head.", "forward_head.", "inverse_head.")


def _load(path):
    return torch.load(path, weights_only=True)


def _initial_model(cfg):
    """The model pre-training starts from (the same seed as a run without pre-training)."""
    torch.manual_seed(cfg.seed)
    return make_srl_model(("track", "car")).state_dict()


def assert_learned(pretrained, initial, prefixes):
    """Every parameter under each prefix moved during pre-training."""
    for name, value in initial.items():
        if name.startswith(prefixes):
            assert not torch.equal(pretrained[name], value), name


def test_fixed_representation_after_pretraining_trains_only_the_q_head(smoke_config, tmp_path):
    cfg = smoke_config("pretrain_torcs", VECTOR_ONLY, "method=fixed", "pretrain.objective=srl")
    result = pretrain_and_train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    episodes = (tmp_path / "collect" / "episodes.jsonl").read_text()
    assert '"track": "pretrain"' in episodes  # the dataset comes from the fifth track
    pretrained, final = (
        _load(tmp_path / "pretrain" / "model.pt"),
        _load(tmp_path / "train" / "model.pt"),
    )
    # The SRL stage shaped the representation: the encoder and every SRL head learned.
    assert_learned(pretrained, _initial_model(cfg), ("encoder.", *SRL_HEADS))
    for name, value in pretrained.items():
        if name.startswith("encoder."):
            assert torch.equal(final[name], value), name
    assert not torch.equal(final["q_head.module.weight"], pretrained["q_head.module.weight"])


@pytest.mark.torcs
def test_pretraining_on_real_torcs_collects_on_the_fifth_track_and_tests_on_the_pool(
    smoke_config, tmp_path
):
    cfg = smoke_config(
        "pretrain_torcs", "tracks=torcs", VECTOR_ONLY, "method=fixed", "pretrain.objective=srl"
    )
    result = pretrain_and_train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    collected = (tmp_path / "collect" / "episodes.jsonl").read_text().splitlines()
    assert collected and {json.loads(line)["track"] for line in collected} == {"forza"}
    trained = (tmp_path / "train" / "episodes.jsonl").read_text().splitlines()
    assert {json.loads(line)["track"] for line in trained} == {"g-track-1"}
    evaluations = (tmp_path / "train" / "eval.jsonl").read_text().splitlines()
    assert {json.loads(line)["track"] for line in evaluations} == {
        "e-track-2",
        "e-track-3",
        "e-track-4",
    }


def test_pretraining_with_rl_loss_then_alt_starts_from_the_pretrained_model(
    smoke_config, tmp_path, monkeypatch
):
    updaters = record_updaters(monkeypatch)  # collection, pre-training, on-line
    cfg = smoke_config("pretrain_torcs", VECTOR_ONLY, "method=alt", "pretrain.objective=srl_rl")
    result = pretrain_and_train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    pretrained = _load(tmp_path / "pretrain" / "model.pt")
    assert (tmp_path / "train" / "eval.jsonl").exists()
    # srl_rl trains the Q head and the SRL heads during pre-training (eq. 9 on the dataset).
    assert_learned(pretrained, _initial_model(cfg), ("encoder.", "q_head.", *SRL_HEADS))
    collect, pretrain, online = updaters
    assert (collect.method, pretrain.method, online.method) == ("rl", "srl_rl", "alt")
    assert online.initial_state.keys() == pretrained.keys()
    for name, value in pretrained.items():
        assert torch.equal(online.initial_state[name], value), name


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("method=sim", "after pre-training"),
        ("pretrain.track=track1", "separate track"),
        (
            "pretrain.objective=srl_only",
            r"unknown pretrain.objective 'srl_only'.*\('srl', 'srl_rl'\)",
        ),
    ],
)
def test_bad_pretraining_settings_are_named(override, named, smoke_config, tmp_path):
    with pytest.raises(ValueError, match=named):
        pretrain_and_train(smoke_config("pretrain_torcs", override), run_dir=tmp_path)


def test_pretraining_calibrates_the_coefficients_when_auto(smoke_config, tmp_path):
    # With every c_i = 1 the auto-encoders' gradients dominate the embedding (§III-A's rule
    # makes the weighted terms' embedding-gradient norms equal instead).
    cfg = smoke_config("pretrain_torcs", VECTOR_ONLY, "method=fixed", "pretrain.objective=srl")
    assert cfg.srl.coefs == "auto"
    pretrain_and_train(cfg, run_dir=tmp_path)
    chosen = json.loads((tmp_path / "pretrain" / "coefs.json").read_text())
    assert set(chosen) == {t for t in cfg.srl.terms if t != "autoencoding_pixels"}
    assert all(value > 0 for value in chosen.values())
    assert len({round(value, 6) for value in chosen.values()}) > 1  # not all left at 1


def test_a_shared_dataset_is_collected_in_its_own_directory(smoke_config, tmp_path):
    shared, run = tmp_path / "dataset", tmp_path / "run"
    cfg = smoke_config("pretrain_torcs", VECTOR_ONLY, "method=fixed", f"pretrain.dataset={shared}")
    pretrain_and_train(cfg, run_dir=run)
    assert (shared / "model.pt").exists() and (run / "train" / "model.pt").exists()
    assert not (run / "collect").exists()
