"""sac: TorchRL's SACLoss plus the SRL terms (eq. 9) on the stand-in's continuous actions."""

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs import ProceduralRacingEnv
from torchrl_srl.methods.sac import SACUpdater
from torchrl_srl.modules.actor_critic import make_sac_model
from torchrl_srl.objectives import AGENT_TERMS

VECTOR = ("track", "car")


def continuous_replay(steps=50, cars=8):
    env = ProceduralRacingEnv("track1", batch_size=cars, pixels=False, actions="continuous")
    env.set_seed(0)
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(steps * cars))
    with torch.no_grad():
        replay.extend(env.rollout(steps, break_when_any_done=False).reshape(-1))
    return env, replay


def test_sac_with_srl_terms_lowers_the_critics_td_error_and_shapes_the_encoder():
    torch.manual_seed(0)
    env, replay = continuous_replay()
    model = make_sac_model(VECTOR, env.action_spec, embedding_dim=30, reconstruct=["track"])
    terms = [*AGENT_TERMS, "autoencoding_track"]
    updater = SACUpdater(model, terms=terms, reward_scale=0.05, lr=1e-3)
    held_out = replay.sample(256)

    def td_error():
        td = held_out.clone()
        with torch.no_grad():
            updater.sim_loss(td)
        return td["td_error"].mean().item()

    before = td_error()
    encoder_before = [p.clone() for p in model.encoder.parameters()]
    metrics = updater.run(replay, 100, 16)
    assert td_error() < 0.6 * before
    assert {f"loss_{t}" for t in terms} | {"loss_rl"} <= set(metrics)
    assert updater.num_updates == 100
    assert any(
        not torch.equal(a, b)
        for a, b in zip(encoder_before, model.encoder.parameters(), strict=True)
    )


def test_no_terms_is_plain_sac_whose_critics_alone_train_the_encoder():
    torch.manual_seed(0)
    env, replay = continuous_replay(steps=10)
    model = make_sac_model(VECTOR, env.action_spec, embedding_dim=30)
    updater = SACUpdater(model)
    batch = updater.sample(replay, 16)
    sac_parts = {"rl_loss_actor", "rl_loss_qvalue", "rl_loss_alpha", "rl_alpha", "rl_entropy"}
    assert set(updater.sim_loss(batch).keys()) == {"loss_rl", *sac_parts}
    embedded = model.transition_encoder(batch.copy())
    losses = updater.sac(embedded)
    losses["loss_actor"].backward(retain_graph=True)
    assert all(p.grad is None for p in model.encoder.parameters())
    assert all(p.grad is not None for p in model.actor.parameters())
    losses["loss_qvalue"].backward()
    assert all(p.grad is not None for p in model.encoder.parameters())


def test_policies_act_in_the_box_and_greedy_is_deterministic():
    torch.manual_seed(0)
    env, _ = continuous_replay(steps=1)
    model = make_sac_model(VECTOR, env.action_spec, embedding_dim=30)
    td = env.reset()
    greedy = [model.greedy_policy(td.clone())["action"] for _ in range(2)]
    assert torch.equal(*greedy)
    assert env.action_spec.is_in(greedy[0].detach())


def test_a_discrete_action_spec_is_refused_naming_it():
    env = ProceduralRacingEnv("track1", pixels=False)
    with pytest.raises(ValueError, match=r"continuous .*Bounded.* got Categorical"):
        make_sac_model(VECTOR, env.action_spec, embedding_dim=30)


def test_a_term_whose_head_the_agent_lacks_is_named():
    env, _ = continuous_replay(steps=1)
    model = make_sac_model(VECTOR, env.action_spec, embedding_dim=30)  # no decoders
    with pytest.raises(ValueError, match=r"cannot have SRL terms \['autoencoding_track'\]"):
        SACUpdater(model, terms=["slowness", "autoencoding_track"])
