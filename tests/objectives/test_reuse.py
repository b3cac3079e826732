"""The SRL terms on an agent of one's own: any TensorDict encoder, any action spec."""

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import (
    Bounded,
    Categorical,
    LazyTensorStorage,
    MultiOneHot,
    OneHot,
    TensorDictReplayBuffer,
    Unbounded,
)
from torchrl.envs import GymEnv
from torchrl.modules import QValueModule
from torchrl.objectives import DQNLoss, HardUpdate

from torchrl_srl.modules import TransitionEncoder
from torchrl_srl.objectives import (
    AGENT_TERMS,
    InverseDynamicsLoss,
    SRLLoss,
    make_srl_terms_for,
    sum_losses,
)


class CountingMLP(nn.Linear):
    calls = 0

    def forward(self, x):
        type(self).calls += 1
        return super().forward(x)


def own_encoder(obs_dim=4, embedding_dim=8, out_key="z"):
    return TensorDictModule(CountingMLP(obs_dim, embedding_dim), ["observation"], [out_key])


def batch(n=6, obs_dim=4, action=None):
    td = TensorDict(
        {
            "observation": torch.randn(n, obs_dim),
            "action": torch.randint(0, 3, (n,)) if action is None else action,
            "index": torch.arange(0, 3 * n, 3),
            "next": {"observation": torch.randn(n, obs_dim), "reward": torch.randn(n, 1)},
        },
        [n],
    )
    return td


def test_transition_encoder_embeds_root_and_next_of_a_users_encoder_in_one_call():
    encoder = own_encoder()
    td = batch()
    CountingMLP.calls = 0
    TransitionEncoder(encoder)(td)
    assert CountingMLP.calls == 1
    linear = encoder.module
    torch.testing.assert_close(td["z"], linear(td["observation"]))
    torch.testing.assert_close(td["next", "z"], linear(td["next", "observation"]))


def test_transition_encoder_takes_a_sequential_encoder_and_names_its_embedding():
    encoder = TensorDictSequential(
        TensorDictModule(nn.Linear(4, 5), ["observation"], ["hidden"]),
        TensorDictModule(nn.Linear(5, 3), ["hidden"], ["z"]),
    )
    with pytest.raises(ValueError, match=r"writes \['hidden', 'z'\].*embedding_key="):
        TransitionEncoder(encoder)
    td = TransitionEncoder(encoder, embedding_key="z")(batch())
    assert td["z"].shape == td["next", "z"].shape == (6, 3)


@pytest.mark.parametrize(
    "spec, action",
    [
        (Categorical(3), torch.randint(0, 3, (6,))),
        (OneHot(3), nn.functional.one_hot(torch.randint(0, 3, (6,)), 3)),
        (Bounded(-1.0, 1.0, shape=(2,)), torch.rand(6, 2) * 2 - 1),
    ],
    ids=["Categorical", "OneHot", "Bounded"],
)
def test_terms_for_any_action_spec_train_a_users_encoder(spec, action):
    torch.manual_seed(0)
    encoder = own_encoder(out_key="z")
    terms = make_srl_terms_for(spec, embedding_dim=8, terms=AGENT_TERMS, embedding_key="z")
    loss = SRLLoss(TransitionEncoder(encoder), terms)
    out = loss(batch(action=action))
    assert set(out.keys()) >= {f"loss_{name}" for name in AGENT_TERMS}
    sum_losses(out).backward()
    assert encoder.module.weight.grad.abs().sum() > 0
    for name in ("reward_prediction", "inverse_dynamics", "forward_dynamics"):
        head = next(terms[name].parameters())
        assert head.grad is not None and head.grad.abs().sum() > 0, name


def test_continuous_inverse_dynamics_is_the_squared_error_of_the_predicted_action():
    head = TensorDictModule(nn.Linear(4, 2), ["z", ("next", "z")], ["action_prediction"])
    with torch.no_grad():
        head.module.weight.zero_()
        head.module.bias.copy_(torch.tensor([0.5, -0.5]))

    class Concat(nn.Module):
        def __init__(self, linear):
            super().__init__()
            self.linear = linear

        def forward(self, root, following):
            return self.linear(torch.cat([root, following], -1))

    head.module = Concat(head.module)
    td = TensorDict(
        {
            "z": torch.zeros(1, 2),
            "next": {"z": torch.zeros(1, 2)},
            "action": torch.tensor([[1.0, 1.0]]),
        },
        [1],
    )
    loss = InverseDynamicsLoss(head, actions="continuous")(td)["loss_inverse_dynamics"]
    assert loss.item() == pytest.approx(0.5**2 + 1.5**2)
    with pytest.raises(ValueError, match="needs a float action vector at 'action'"):
        InverseDynamicsLoss(head, actions="continuous")(td.set("action", torch.tensor([[1, 1]])))


def test_bad_specs_terms_and_keys_name_what_was_expected():
    with pytest.raises(ValueError, match=r"Unbounded.*expected Categorical, OneHot or a floating"):
        make_srl_terms_for(Unbounded(shape=(2,)), embedding_dim=8)
    with pytest.raises(ValueError, match="MultiOneHot"):
        make_srl_terms_for(MultiOneHot([2, 3]), embedding_dim=8)
    with pytest.raises(ValueError, match=r"unknown SRL terms \['autoencoding_car'\]"):
        make_srl_terms_for(Categorical(3), embedding_dim=8, terms=["autoencoding_car"])
    with pytest.raises(ValueError, match="embedding_dim must be a positive int"):
        make_srl_terms_for(Categorical(3), embedding_dim=0)
    with pytest.raises(KeyError, match=r"TransitionEncoder needs \(.*next.*observation"):
        TransitionEncoder(own_encoder())(batch().exclude(("next", "observation")))
    with pytest.raises(TypeError, match="needs a TensorDictModule encoder"):
        TransitionEncoder(nn.Linear(4, 8))
    terms = make_srl_terms_for(Categorical(3), embedding_dim=8, terms=["slowness"])
    with pytest.raises(KeyError, match=r"SlownessLoss reads .*embedding.*TransitionEncoder"):
        terms["slowness"](batch())


def test_stock_dqn_loss_with_a_users_encoder_and_our_terms_learns_cartpole_q_values():
    """TorchRL's own DQNLoss, the user's encoder inside its Q-network, our terms beside it."""
    torch.manual_seed(0)
    env = GymEnv("CartPole-v1")
    env.set_seed(0)
    encoder = TensorDictModule(
        nn.Sequential(nn.Linear(4, 32), nn.ReLU(), nn.Linear(32, 16)), ["observation"], ["z"]
    )
    q_network = TensorDictSequential(
        encoder,
        TensorDictModule(nn.Linear(16, 2), ["z"], ["action_value"]),
        QValueModule(spec=env.action_spec),
    )
    dqn = DQNLoss(q_network, action_space=env.action_spec, delay_value=True)
    dqn.make_value_estimator(gamma=0.9)
    # The target network stays as built: the TD error measures the critic's regression alone.
    HardUpdate(dqn, value_network_update_interval=10**6)
    terms = make_srl_terms_for(env.action_spec, embedding_dim=16, embedding_key="z")
    loss = SRLLoss(TransitionEncoder(encoder), terms, rl_loss=dqn, srl_coef=0.1)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-3)
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(1000))
    with torch.no_grad():
        replay.extend(env.rollout(300, break_when_any_done=False))
    held_out = replay.sample(256)

    def td_error_and_forward_dynamics():
        td = held_out.clone()
        with torch.no_grad():
            out = loss(td)
        return td["td_error"].mean().item(), out["raw_forward_dynamics"].item()

    td_before, forward_before = td_error_and_forward_dynamics()
    for _ in range(200):
        out = loss(replay.sample(32))
        optim.zero_grad()
        sum_losses(out).backward()
        optim.step()
    td_after, forward_after = td_error_and_forward_dynamics()
    assert td_after < 0.2 * td_before
    assert forward_after < forward_before
