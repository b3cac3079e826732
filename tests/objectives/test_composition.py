"""The losses composed: eq. (9)/(10) on one encoder and one optimiser, key renames, calibration,
Q-fix in the alt schedule, an SRL term on a continuous-action TorchRL loss, and bad input."""

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.objectives import DDPGLoss, HardUpdate, SoftUpdate

from torchrl_srl.modules import (
    MultimodalEncoder,
    TransitionEncoder,
    make_srl_model,
    reading_embedding,
)
from torchrl_srl.objectives import (
    AutoEncodingLoss,
    QFixLoss,
    RewardPredictionLoss,
    SlownessLoss,
    SRLLoss,
    calibrate_coefficients,
    embedding_gradient_norms,
    make_dqn_loss,
    make_srl_terms,
    sum_losses,
    unique_parameters,
)


def dqn_for(model, interval=3):
    dqn = make_dqn_loss(model)
    return dqn, HardUpdate(dqn, value_network_update_interval=interval)


def test_sim_builds_one_optimiser_without_duplicates_and_trains(transitions):
    torch.manual_seed(0)
    model = make_srl_model()
    dqn, updater = dqn_for(model)
    sim = SRLLoss(model.transition_encoder, make_srl_terms(model), rl_loss=dqn)
    params = list(sim.parameters())
    assert len({id(p) for p in params}) == len(params)
    assert {id(p) for p in params} == {id(p) for p in model.parameters()}
    assert len(unique_parameters(sim, dqn, model)) == len(params)
    optim = torch.optim.Adam(params, lr=1e-3)  # would warn on duplicates
    td = transitions(8)
    target_before = dqn.target_value_network_params.clone()
    losses = []
    for _ in range(12):
        out = sim(td)
        loss = sum_losses(out)
        optim.zero_grad()
        loss.backward()
        optim.step()
        updater.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0]
    assert set(out.keys()) >= {"loss_rl", "loss_slowness", "raw_slowness"}
    assert "td_error" in td.keys()  # the RL loss's priority reaches the caller's batch
    after = dqn.target_value_network_params
    changed = sum((after[k] - target_before[k]).abs().sum() for k in after.keys(True, True))
    assert changed.item() > 0  # HardUpdate copied the trained encoder and head


def test_qfix_is_zero_after_the_snapshot_and_positive_after_an_rl_step(transitions):
    torch.manual_seed(0)
    model = make_srl_model(("track", "car"))
    dqn, _ = dqn_for(model)
    qfix = QFixLoss(model.q_network)
    alt = SRLLoss(model.transition_encoder, make_srl_terms(model), qfix=qfix)
    optim = torch.optim.Adam(unique_parameters(alt, dqn), lr=1e-3)
    experiences = transitions(16, ("track", "car"))
    qfix.snapshot_(experiences)
    batches = experiences.split(8)
    assert alt(batches[1])["loss_qfix"].item() == 0.0
    loss = dqn(batches[0])["loss"]
    optim.zero_grad()
    loss.backward()
    optim.step()
    assert alt(batches[1])["loss_qfix"].item() > 0.0
    taken = QFixLoss(model.q_network, taken_action_only=True)
    taken.snapshot_(experiences)
    assert taken(experiences)["loss_qfix"].item() == 0.0


def test_set_keys_renames_work_end_to_end(transitions):
    torch.manual_seed(0)
    reference_model = make_srl_model(("track", "car"))
    td = transitions(6, ("track", "car"))
    reference = {
        n: sum_losses(t(reference_model.transition_encoder(td.copy()))).item()
        for n, t in make_srl_terms(reference_model).items()
    }

    # Same weights, every key renamed: observations, embedding, action and reward.
    encoder = MultimodalEncoder(
        ("track", "car"), obs_keys={"track": "range", "car": ("sensors", "car")}, out_key="z"
    )
    model = make_srl_model(("track", "car"), embedding_key="z", action_key="act")
    model.encoder = encoder
    model.transition_encoder = TransitionEncoder(encoder)
    model.load_state_dict(reference_model.state_dict())
    renamed = td.rename_key_("track", "range").rename_key_("action", "act")
    renamed = renamed.rename_key_(("next", "track"), ("next", "range"))
    renamed["sensors", "car"] = renamed.pop("car")
    renamed["next", "sensors", "car"] = renamed["next"].pop("car")
    renamed["next", "r"] = renamed["next"].pop("reward")
    terms = make_srl_terms(model)
    terms["reward_prediction"].set_keys(reward="r")
    terms["inverse_dynamics"].set_keys(action="act")
    terms["autoencoding_track"].set_keys(observation="range")
    assert ("next", "r") in terms["reward_prediction"].in_keys
    assert "act" in terms["inverse_dynamics"].in_keys
    assert ("next", "z") in terms["slowness"].in_keys
    srl = SRLLoss(model.transition_encoder, terms)
    out = srl(renamed)
    for name, value in reference.items():
        assert out[f"raw_{name}"].item() == pytest.approx(value, rel=1e-5), name


def test_calibration_matches_srl_gradient_norms_to_the_rl_term_and_prints_them(transitions, capsys):
    torch.manual_seed(0)
    model = make_srl_model()
    dqn, _ = dqn_for(model)
    names = ["autoencoding_pixels", "autoencoding_track", "slowness", "inverse_dynamics"]
    terms = make_srl_terms(model, [*names, "diversity"], probe=["diversity"])
    loss = SRLLoss(model.transition_encoder, terms, rl_loss=dqn)
    batches = [transitions(8, seed=s) for s in range(2)]
    coefs = calibrate_coefficients(loss, batches)
    printed = capsys.readouterr().out
    for name in [*names, "rl"]:
        assert name in printed
    assert coefs["diversity"] == 1.0  # probe-only: left alone
    norms = embedding_gradient_norms(loss, batches)
    weighted = [coefs[n] * norms[n] for n in names]
    # Each weighted SRL term matches the RL term, so c_SRL = 0.5 makes them half of it (§V).
    assert weighted == pytest.approx([norms["rl"]] * len(names), rel=1e-4)
    assert coefs["autoencoding_pixels"] < coefs["slowness"]  # 3072 squared errors vs 30
    assert loss.coefs() == pytest.approx(coefs)


def test_probe_terms_are_weighted_by_their_own_coefficient_only(transitions):
    model = make_srl_model(("track", "car"))
    terms = make_srl_terms(model, ["slowness", "reward_prediction"], probe=["reward_prediction"])
    loss = SRLLoss(model.transition_encoder, terms, coefs={"slowness": 2.0}, srl_coef=0.5)
    loss.set_coefs(reward_prediction=3.0)
    out = loss(transitions(4, ("track", "car")))
    assert out["loss_slowness"].item() == pytest.approx(1.0 * out["raw_slowness"].item())
    assert out["loss_reward_prediction"].item() == pytest.approx(
        3.0 * out["raw_reward_prediction"].item()
    )
    loss.srl_coef = 0.1  # schedulable buffer, in place
    assert loss.srl_coef.item() == pytest.approx(0.1)


def test_srl_terms_attach_to_a_continuous_action_ddpg_loss_unchanged(transitions):
    """An SRL term on TorchRL's DDPGLoss (track/car observations, 2-d continuous action)."""
    torch.manual_seed(0)
    encoder = MultimodalEncoder(("track", "car"))
    actor = TensorDictSequential(
        encoder,
        TensorDictModule(
            nn.Sequential(nn.Linear(30, 2), nn.Tanh()), in_keys=["embedding"], out_keys=["action"]
        ),
    )

    class Critic(nn.Module):
        def __init__(self):
            super().__init__()
            self.linear = nn.Linear(32, 1)

        def forward(self, embedding, action):
            return self.linear(torch.cat([embedding, action], -1))

    critic = TensorDictSequential(
        encoder,
        TensorDictModule(
            Critic(), in_keys=["embedding", "action"], out_keys=["state_action_value"]
        ),
    )
    ddpg = DDPGLoss(actor, critic)
    ddpg.make_value_estimator(gamma=0.95)
    updater = SoftUpdate(ddpg, tau=0.05)
    decoder = TensorDictModule(nn.Linear(30, 19), in_keys=["embedding"], out_keys=["recon"])
    terms = {
        "slowness": SlownessLoss(),
        "autoencoding_track": AutoEncodingLoss(decoder, modality="track"),
    }
    loss = SRLLoss(TransitionEncoder(encoder), terms, rl_loss=ddpg, srl_coef=0.1)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-3)
    td = transitions(16, ("track", "car"))
    td["action"] = torch.rand(16, 2) * 2 - 1
    first = None
    for _ in range(15):
        out = loss(td)
        optim.zero_grad()
        sum_losses(out).backward()
        assert encoder.encoders["track"][0].weight.grad.abs().sum() > 0
        optim.step()
        updater.step()
        first = first if first is not None else out["raw_autoencoding_track"].item()
    assert torch.isfinite(out["loss_rl"])
    assert out["raw_autoencoding_track"].item() < first


def test_bad_keys_shapes_and_settings_give_clear_errors(transitions):
    model = make_srl_model(("track", "car"))
    td = transitions(4, ("track", "car"))
    with pytest.raises(KeyError, match=r"SlownessLoss reads .*TransitionEncoder"):
        SlownessLoss()(td)
    with pytest.raises(ValueError):
        SlownessLoss().set_keys(embeding="z")
    model.transition_encoder(td)
    td["next", "reward"] = torch.zeros(4)
    with pytest.raises(ValueError, match=r"reward prediction has shape \(4, 1\).*\(4,\)"):
        RewardPredictionLoss(model.reward_head)(td)
    with pytest.raises(KeyError, match="'index'"):
        make_srl_terms(model, ["diversity"])["diversity"](td.exclude("index"))
    with pytest.raises(ValueError, match="needs discrete actions"):
        make_srl_terms(model, ["inverse_dynamics"])["inverse_dynamics"](
            td.set("action", torch.zeros(4))
        )
    with pytest.raises(RuntimeError, match="snapshot_"):
        QFixLoss(model.q_network)(td)
    with pytest.raises(ValueError, match="reduction"):
        SlownessLoss(reduction="avg")
    with pytest.raises(
        ValueError, match=r"\['autoencoding_pixels'\]: it offers \['autoencoding_track'"
    ):
        make_srl_terms(model, ["autoencoding_pixels"])
    with pytest.raises(ValueError, match=r"unknown SRL term 'slow'.*'slowness'"):
        make_srl_terms(model, ["slow"])
    with pytest.raises(ValueError, match="coefs name unknown terms"):
        SRLLoss(model.transition_encoder, {"slowness": SlownessLoss()}, coefs={"slow": 1.0})
    with pytest.raises(ValueError, match="no reconstruction target"):
        AutoEncodingLoss(model.reward_head, modality="car")
    with pytest.raises(ValueError, match="flat batch"):
        QFixLoss(model.q_network).snapshot_(TensorDict({}, [2, 2]))


def test_qfix_on_tensors_gives_the_q_networks_snapshot_loss_and_gradients_bitwise(transitions):
    torch.manual_seed(0)
    model = make_srl_model(("track", "car"))
    experiences = transitions(32, ("track", "car"))
    results = []
    for tensor_path in (True, False):
        qfix = QFixLoss(reading_embedding(model.q_network))
        assert qfix._tensor_q is not None
        if not tensor_path:
            qfix.__dict__["_tensor_q"] = None  # the Q-network's own forward
        phase = experiences.clone()
        qfix.snapshot_(phase)
        bias = model.q_head.module.bias.detach().clone()
        with torch.no_grad():
            model.q_head.module.bias.add_(0.1)  # Q drifts from its snapshot
        batch = model.transition_encoder(phase[:16].clone())
        loss = qfix(batch)["loss_qfix"]  # of the embedding batch holds
        grads = torch.autograd.grad(loss, list(model.parameters()), allow_unused=True)
        with torch.no_grad():
            model.q_head.module.bias.copy_(bias)
        results.append((qfix.q_snapshot, loss, grads))
    (snapshot, loss, grads), (snapshot_ref, loss_ref, grads_ref) = results
    assert torch.equal(snapshot, snapshot_ref) and loss.item() > 0 and torch.equal(loss, loss_ref)
    for g, g_ref in zip(grads, grads_ref, strict=True):
        assert (g is None) == (g_ref is None) and (g is None or torch.equal(g, g_ref))


def test_weights_follow_coefficients_set_in_place_assigned_or_cast(transitions):
    model = make_srl_model(("track", "car"))
    terms = make_srl_terms(model, ["slowness", "diversity"])
    loss = SRLLoss(model.transition_encoder, terms, srl_coef=0.5, coefs={"diversity": 0.0})
    batch = transitions(8, ("track", "car"))
    first = loss(batch.clone())
    assert "loss_diversity" not in first.keys()
    loss.set_coefs(diversity=2.0)
    loss.srl_coef = 0.25
    second = loss(batch.clone())
    for name, coef in (("slowness", 1.0), ("diversity", 2.0)):
        assert torch.equal(second[f"loss_{name}"], 0.25 * coef * second[f"raw_{name}"])
    loss.double()  # new buffers
    third = loss(batch.apply(lambda x: x.double() if x.is_floating_point() else x))
    assert third["loss_slowness"].dtype == torch.float64
    assert torch.equal(third["loss_slowness"], 0.25 * third["raw_slowness"])
