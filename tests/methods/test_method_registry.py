import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.methods import METHODS, Method, SACUpdater, Updater
from torchrl_srl.methods.per_batch import updates_on
from torchrl_srl.modules import make_srl_model
from torchrl_srl.modules.actor_critic import make_sac_model


@pytest.fixture
def scratch_registry(monkeypatch):
    """Registrations made by a test are dropped after it."""
    monkeypatch.setattr(METHODS, "_entries", dict(METHODS._entries))


def test_the_papers_methods_are_registered_for_where_they_are_used():
    assert METHODS.names(online=True) == ("rl", "sim", "alt", "sac")
    assert METHODS.names(pretraining=True) == ("srl", "srl_rl")
    assert METHODS.names(after_pretraining=True) == ("rl", "alt")


def test_each_method_names_the_updater_class_that_runs_it():
    assert {name: METHODS.get(name).updater for name in METHODS} == {
        "rl": Updater,
        "sim": Updater,
        "alt": Updater,
        "srl": Updater,
        "srl_rl": Updater,
        "sac": SACUpdater,
    }


def test_an_updater_refuses_a_method_that_another_class_runs_naming_both():
    with pytest.raises(
        ValueError,
        match=r"Updater does not run method 'sac' \(SACUpdater does\): "
        r"expected one of \('rl', 'sim', 'alt', 'srl', 'srl_rl'\)",
    ):
        Updater(make_srl_model(("track", "car")), "sac")
    env = ProceduralRacingEnv("track1", pixels=False, actions="continuous")
    model = make_sac_model(("track", "car"), env.action_spec, embedding_dim=30)
    with pytest.raises(
        ValueError, match=r"SACUpdater does not run method 'sim' \(Updater does\).*\('sac',\)"
    ):
        SACUpdater(model, "sim", terms=["slowness"])


def test_a_registered_method_runs_through_the_updater(scratch_registry):
    # Plain eq. (9) updates that leave the target network alone: one file, one registration.
    METHODS.register(
        "sim_frozen_target",
        Method(updates_on("sim_loss", refresh_target=False), Updater, needs_srl_terms=True),
    )
    env = ProceduralRacingEnv("track1", batch_size=2, pixels=False)
    env.set_seed(0)
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(100))
    replay.extend(env.rollout(20, break_when_any_done=False).reshape(-1))
    updater = Updater(make_srl_model(("track", "car")), "sim_frozen_target", terms=["slowness"])
    target = [p.clone() for p in updater.dqn.target_value_network_params.values(True, True)]
    metrics = updater.run(replay, num_updates=3, batch_size=8)
    assert updater.num_updates == 3 and {"loss_rl", "loss_slowness"} <= set(metrics)
    after = list(updater.dqn.target_value_network_params.values(True, True))
    assert all(torch.equal(a, b) for a, b in zip(target, after, strict=True))
    with pytest.raises(ValueError, match="needs at least one SRL term"):
        Updater(make_srl_model(("track", "car")), "sim_frozen_target")
