import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.methods import (
    METHODS,
    AltUpdater,
    Method,
    RLUpdater,
    SACUpdater,
    SimUpdater,
    SRLUpdater,
    Updater,
)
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
        "rl": RLUpdater,
        "sim": SimUpdater,
        "alt": AltUpdater,
        "srl": SRLUpdater,
        "srl_rl": SimUpdater,
        "sac": SACUpdater,
    }


@pytest.mark.parametrize(
    ("method", "losses"),
    [
        ("rl", ["rl_loss"]),
        ("sim", ["sim_loss"]),
        ("alt", ["sim_loss", "srl_phase_loss", "rl_loss"]),
        ("srl", ["srl_only_loss"]),
        ("srl_rl", ["sim_loss"]),
    ],
)
def test_updater_builds_its_methods_class_with_only_the_losses_it_uses(method, losses):
    updater = Updater(make_srl_model(("track", "car")), method, terms=["slowness"])
    assert type(updater) is METHODS.get(method).updater
    assert updater.compositions == tuple(getattr(updater, name) for name in losses)
    built = {"rl_loss", "sim_loss", "srl_phase_loss", "srl_only_loss"}
    # rl: eq. (9) without SRL terms is its RL loss
    aliases = {"sim_loss"} if method == "rl" else set()
    assert {name for name in built if hasattr(updater, name)} == {*losses, *aliases}
    assert hasattr(updater, "qfix") == (method == "alt")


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
        ValueError, match=r"SACUpdater does not run method 'sim' \(SimUpdater does\).*\('sac',\)"
    ):
        SACUpdater(model, "sim", terms=["slowness"])
    with pytest.raises(
        ValueError, match=r"AltUpdater does not run method 'sim' \(SimUpdater does\).*\('alt',\)"
    ):
        AltUpdater(make_srl_model(("track", "car")), "sim", terms=["slowness"])


class FrozenTargetSimUpdater(SimUpdater):
    """Plain eq. (9) updates that leave the target network alone."""

    def update(self, replay_buffer, num_updates, batch_size, metrics):
        for _ in range(num_updates):
            self.step(self.sim_loss, self.sample(replay_buffer, batch_size), metrics)


def test_a_registered_method_runs_through_the_updater(scratch_registry):
    # One class, one registration.
    METHODS.register("sim_frozen_target", Method(FrozenTargetSimUpdater, needs_srl_terms=True))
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
