"""The updater a config builds: the class its method's registry entry names, with the settings
the config gives, for on-line training and pre-training alike; and what init.model must fit."""

import dataclasses

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.training.spies import record_updaters
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods import METHODS
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.agent import make_updater
from torchrl_srl.training.loop import train
from torchrl_srl.training.pretraining import _pretrain

VECTOR_ONLY = "env.modalities=[track,car]"


def test_the_updater_is_the_class_the_method_registry_names(smoke_config, monkeypatch):
    class Custom(METHODS.get("sim").updater):
        pass

    entries = dict(METHODS._entries)
    entries["sim_custom"] = dataclasses.replace(entries["sim"], updater=Custom)
    monkeypatch.setattr(METHODS, "_entries", entries)
    cfg = smoke_config("sim_torcs", VECTOR_ONLY, "optim.max_grad_norm=2.0")
    updater = make_updater(cfg, make_srl_model(("track", "car")), "sim_custom", None)
    assert type(updater) is Custom and updater.method == "sim_custom"
    assert updater.max_grad_norm == 2.0


def test_pretraining_takes_the_runs_clipping_and_probe_only_terms(
    smoke_config, tmp_path, monkeypatch
):
    updaters = record_updaters(monkeypatch)
    cfg = smoke_config(
        "pretrain_torcs",
        VECTOR_ONLY,
        "pretrain.objective=srl",
        "srl.terms=[slowness,reward_prediction]",
        "srl.probe=[reward_prediction]",
        "+srl.coefs={slowness:0.0,reward_prediction:1.0}",
        "optim.max_grad_norm=2.0",
    )
    dataset = TensorDictReplayBuffer(storage=LazyTensorStorage(64))
    dataset.extend(random_transitions(64, ("track", "car")).exclude("index"))
    torch.manual_seed(cfg.seed)
    initial = make_srl_model(("track", "car")).state_dict()
    _pretrain(cfg, dataset, tmp_path)
    (pretrain,) = updaters
    assert pretrain.max_grad_norm == 2.0
    # c_slowness = 0 and reward prediction probe-only: its head learns, the encoder does not.
    pretrained = torch.load(tmp_path / "model.pt", weights_only=True)
    for name, value in initial.items():
        if name.startswith(("encoder.", "reward_head.")):
            assert torch.equal(pretrained[name], value) == name.startswith("encoder."), name


@pytest.mark.parametrize(
    ("recipe", "override", "named"),
    [
        # pre-training's Q-network model (the same encoder) into SAC's actor-critic model
        (
            "sac_torcs",
            "model.embedding_dim=30",
            r"expected a state_dict of the SACModel of method 'sac', got one that lacks entries "
            r"under actor, .*qvalue and has entries under q_head, q_network the model has not",
        ),
        (
            "rl_torcs",
            "model.embedding_dim=20",
            r"expected a state_dict of the SRLModel of method 'rl', got one whose entries under "
            r"decoders, encoder, .* have other shapes "
            r"\(encoder.track.4.weight: \(30, 25\), the model's \(20, 25\)\)",
        ),
    ],
)
def test_an_init_model_that_does_not_fit_is_named(recipe, override, named, smoke_config, tmp_path):
    path = tmp_path / "model.pt"
    torch.save(make_srl_model(("track", "car"), embedding_dim=30).state_dict(), path)
    cfg = smoke_config(recipe, VECTOR_ONLY, f"init.model={path}", override)
    with pytest.raises(ValueError, match=rf"init.model='{path}': {named}"):
        train(cfg, run_dir=tmp_path / "run")


@pytest.mark.parametrize(("qfix_actions", "taken_only"), [("all", False), ("taken", True)])
def test_srl_qfix_actions_chooses_which_action_values_qfix_holds(
    qfix_actions, taken_only, smoke_config
):
    cfg = smoke_config("alt_torcs", VECTOR_ONLY, f"srl.qfix_actions={qfix_actions}")
    updater = make_updater(cfg, make_srl_model(("track", "car")), "alt", None)
    assert updater.qfix.taken_action_only is taken_only


def test_auto_qfix_coef_is_measured_on_the_drift_of_a_whole_srl_phase(
    smoke_config, tmp_path, monkeypatch
):
    from torchrl_srl.training import run

    measured = []

    def spy(updater, experiences, batch_size):
        measured.append(experiences.shape[0] // batch_size)
        return 0.5, 1.0, 2.0

    monkeypatch.setattr(run, "calibrate_qfix_coef", spy)
    cfg = smoke_config("alt_torcs", VECTOR_ONLY, "srl.alt_phase_updates=100")
    train(cfg, run_dir=tmp_path)
    assert measured == [100]  # one phase of srl.alt_phase_updates updates, once
