"""Which parameters each loss trains: encoder or not, its own head, never targets or snapshots."""

import pytest
import torch
from torchrl.objectives import HardUpdate

from torchrl_srl.modules import AffineHead, MultimodalEncoder, make_srl_model, reading_embedding
from torchrl_srl.objectives import (
    PAPER_GAMMA,
    PAPER_TERMS,
    QFixLoss,
    SRLLoss,
    make_dqn_loss,
    make_srl_terms,
    sum_losses,
)

HEAD_OF_TERM = {
    "autoencoding_pixels": "decoders.pixels",
    "autoencoding_track": "decoders.track",
    "reward_prediction": "reward_head",
    "slowness": None,
    "diversity": None,
    "inverse_dynamics": "inverse_head",
    "forward_dynamics": "forward_head",
}
HEAD_PREFIXES = ("decoders.", "reward_head.", "forward_head.", "inverse_head.", "q_head.")


def grads_by_part(model):
    """{'encoder': bool, '<head>': bool}: whether any parameter of that part has a gradient."""
    reached = {}
    for name, p in model.named_parameters():
        if name.startswith("encoder."):
            part = "encoder"
        else:
            part = next(h for h in HEAD_PREFIXES if name.startswith(h))
            part = ".".join(name.split(".")[:2]) if part == "decoders." else part[:-1]
        has = p.grad is not None and p.grad.abs().sum() > 0
        reached[part] = reached.get(part, False) or bool(has)
    return reached


@pytest.mark.parametrize("probe", [False, True], ids=["trains_encoder", "probe"])
@pytest.mark.parametrize("name", PAPER_TERMS)
def test_each_srl_term_trains_its_head_and_the_encoder_unless_probing(name, probe, transitions):
    model = make_srl_model()
    term = make_srl_terms(model, [name], probe=[name] if probe else [])[name]
    td = transitions(8)
    model.transition_encoder(td)
    loss = sum_losses(term(td))
    if HEAD_OF_TERM[name] is None and probe:
        assert not loss.requires_grad  # a pure diagnostic
        return
    loss.backward()
    reached = grads_by_part(model)
    assert reached.pop("encoder") is (not probe)
    own = HEAD_OF_TERM[name]
    assert {part for part, hit in reached.items() if hit} == ({own} if own else set())


def test_forward_dynamics_target_gradient_follows_the_paper_unless_detached(transitions):
    model = make_srl_model(("track", "car"))
    td = transitions(6, ("track", "car"))
    model.transition_encoder(td)
    following = td["next", "embedding"]
    for detach, reaches in ((False, True), (True, False)):
        term = make_srl_terms(
            model, ["forward_dynamics"], options={"forward_dynamics": {"detach_target": detach}}
        )
        loss = sum_losses(term["forward_dynamics"](td))
        (grad,) = torch.autograd.grad(loss, [following], retain_graph=True, allow_unused=True)
        assert bool(grad is not None and grad.abs().sum() > 0) is reaches


def _sim(model):
    dqn = make_dqn_loss(model)
    HardUpdate(dqn, value_network_update_interval=10)
    return dqn, SRLLoss(model.transition_encoder, make_srl_terms(model), rl_loss=dqn)


def test_dqn_td_target_sends_no_gradient_through_the_next_embedding(transitions):
    model = make_srl_model()
    dqn, _ = _sim(model)
    td = transitions(8)
    model.transition_encoder(td)
    loss = dqn(td)["loss"]  # td holds both embeddings, as SRLLoss hands it on
    g_root, g_next = torch.autograd.grad(
        loss, [td["embedding"], td["next", "embedding"]], allow_unused=True
    )
    assert g_root is not None and g_root.abs().sum() > 0  # RL shapes the representation
    assert g_next is None
    assert all(not p.requires_grad for p in dqn.target_value_network_params.values(True, True))


def test_dqn_in_srl_loss_is_double_dqn_with_target_encoder_and_target_q_head(transitions):
    torch.manual_seed(1)
    model = make_srl_model()
    dqn, sim = _sim(model)
    with torch.no_grad():  # make the target network differ from the online one
        for p in dqn.target_value_network_params.values(True, True):
            p.add_(0.05 * torch.randn_like(p))
    td = transitions(8)
    calls = {"online": 0, "target": 0}
    for name, encoder in (
        ("online", model.encoder),
        ("target", dqn.target_value_network[0].encoder),
    ):
        encoder.pixels.register_forward_hook(lambda *a, n=name: calls.update({n: calls[n] + 1}))
    loss = sim(td)["loss_rl"]
    assert calls == {"online": 1, "target": 1}  # the transition encoder, the target encoder

    target = MultimodalEncoder(model.encoder.modalities)  # loaded with the target parameters
    target_head = AffineHead([30], 6)
    params = dqn.target_value_network_params
    with torch.no_grad():
        target.load_state_dict(
            {k: v for k, v in params["module", "0", "encoder"].flatten_keys(".").items()}
        )
        target_head.load_state_dict(dict(params["module", "1", "module"].flatten_keys(".").items()))
        obs = [td[k] for k in model.encoder.in_keys]
        next_obs = [td["next", k] for k in model.encoder.in_keys]
        next_action = model.q_head.module(model.encoder.embed(next_obs)).argmax(-1, keepdim=True)
        next_q = target_head(target.embed(next_obs)).gather(-1, next_action).squeeze(-1)
        bootstrap = (~td["next", "terminated"]).squeeze(-1).float()
        y = td["next", "reward"].squeeze(-1) + PAPER_GAMMA * bootstrap * next_q
        q = model.q_head.module(model.encoder.embed(obs)).gather(-1, td["action"][:, None])
        expected = (q.squeeze(-1) - y).pow(2).mean()
    torch.testing.assert_close(loss, expected)


def test_qfix_trains_encoder_and_q_head_only_and_never_its_snapshot(transitions):
    model = make_srl_model(("track", "car"))
    qfix = QFixLoss(reading_embedding(model.q_network))
    experiences = transitions(8, ("track", "car"))
    qfix.snapshot_(experiences)
    assert "q_snapshot" in dict(qfix.named_buffers())
    assert not any("snapshot" in n or n.startswith("target_") for n, _ in qfix.named_parameters())
    with torch.no_grad():
        model.q_head.module.bias.add_(1.0)  # move away from the snapshot
    td = experiences.copy()
    model.transition_encoder(td)
    qfix(td)["loss_qfix"].backward()
    reached = grads_by_part(model)
    assert reached.pop("encoder") and reached.pop("q_head")
    assert not any(reached.values())
    assert not qfix.q_snapshot.requires_grad


def test_a_sequential_head_is_run_on_its_keys_and_probing_still_stops_the_encoder(transitions):
    from tensordict.nn import TensorDictModule, TensorDictSequential

    from torchrl_srl.objectives import InverseDynamicsLoss

    model = make_srl_model(("track", "car"))
    head = TensorDictSequential(
        TensorDictModule(torch.nn.Linear(30, 8), in_keys=["embedding"], out_keys=["hidden"]),
        TensorDictModule(torch.nn.Linear(8, 6), in_keys=["hidden"], out_keys=["logits"]),
    )
    td = transitions(6, ("track", "car"))
    model.transition_encoder(td)
    InverseDynamicsLoss(head, probe=True)(td)["loss_inverse_dynamics"].backward()
    assert all(p.grad is not None for p in head.parameters())
    assert all(p.grad is None for p in model.encoder.parameters())
    assert "hidden" not in td.keys()  # the input batch is not written to
