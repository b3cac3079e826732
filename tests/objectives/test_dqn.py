"""DoubleDQNLoss: TorchRL's double DQN, the same numbers, no parameter swaps."""

import copy
import warnings

import pytest
import torch
from tensordict.nn.params import TensorDictParams
from torchrl.objectives import DQNLoss, HardUpdate, SoftUpdate

from torchrl_srl.modules import make_srl_model, reading_embedding
from torchrl_srl.objectives import PAPER_GAMMA, DoubleDQNLoss, make_dqn_loss

VECTOR = ("track", "car")


def torchrl_dqn(model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loss = DQNLoss(
            reading_embedding(model.q_network),
            double_dqn=True,
            delay_value=True,
            action_space=model.action_spec,
        )
    loss.make_value_estimator(gamma=PAPER_GAMMA)
    return loss


def perturb_targets(*losses):
    """Make the target parameters differ from the online ones, identically in every loss."""
    noise = losses[0].target_value_network_params.apply(lambda p: 0.05 * torch.randn_like(p))
    with torch.no_grad():
        for loss in losses:
            loss.target_value_network_params.apply_(lambda p, n: p.add_(n), noise)


def assert_same(reference, ours, td, params):
    """Same loss, td_error and gradients (incl. d/d embeddings when the batch holds them).

    Returns our loss's gradients, in the order of ``params`` then the embeddings."""
    a, b = td.clone(), td.clone()
    wrt = list(params) + [td.get(k) for k in ("embedding", ("next", "embedding")) if k in td]
    expected = reference(a)["loss"]
    got = ours(b)["loss"]
    torch.testing.assert_close(got, expected)
    torch.testing.assert_close(b["td_error"], a["td_error"])
    grads = torch.autograd.grad(got, wrt, allow_unused=True, retain_graph=True)
    for g_ref, g in zip(
        torch.autograd.grad(expected, wrt, allow_unused=True, retain_graph=True),
        grads,
        strict=True,
    ):
        assert (g_ref is None) == (g is None)
        if g is not None:
            torch.testing.assert_close(g, g_ref)
    return grads


@pytest.mark.parametrize("modalities", [VECTOR, ("pixels", "track", "car")], ids=["vector", "all"])
def test_double_dqn_loss_equals_torchrl_dqn_loss_while_training(modalities, transitions):
    torch.manual_seed(0)
    model = make_srl_model(modalities)
    reference, ours = torchrl_dqn(model), make_dqn_loss(model)
    assert isinstance(ours, DoubleDQNLoss)
    updaters = [SoftUpdate(loss, tau=0.3) for loss in (reference, ours)]
    perturb_targets(reference, ours)
    optim = torch.optim.SGD(model.parameters(), lr=0.05)
    for step in range(3):
        td = transitions(8, modalities, seed=step)
        assert_same(reference, ours, td, model.parameters())
        with_embeddings = td.clone()
        model.transition_encoder(with_embeddings)
        # The SRL path: the batch holds the embeddings, the value networks read them.
        *_, d_embedding, d_next_embedding = assert_same(
            reference, ours, with_embeddings, model.parameters()
        )
        # The RL gradient reaches the encoder through the reused embedding, never through the
        # next one (the TD target re-encodes with the target encoder).
        assert d_embedding is not None and d_embedding.abs().sum() > 0
        assert d_next_embedding is None
        optim.zero_grad()
        ours(td)["loss"].backward()
        optim.step()
        for updater in updaters:
            updater.step()


def test_double_dqn_loss_swaps_no_parameters_once_bound(transitions, monkeypatch):
    model = make_srl_model(VECTOR)
    dqn = make_dqn_loss(model)
    HardUpdate(dqn, value_network_update_interval=2)
    td = transitions(8, VECTOR)
    dqn(td)  # binds the target copy to target_value_network_params once
    swaps = []
    original = TensorDictParams.to_module
    monkeypatch.setattr(
        TensorDictParams, "to_module", lambda *a, **k: swaps.append(1) or original(*a, **k)
    )
    for _ in range(3):
        dqn(td)["loss"].backward()
    assert swaps == []


def test_target_network_computes_with_the_target_parameters_after_updates_loads_and_casts(
    transitions,
):
    torch.manual_seed(0)
    model = make_srl_model(VECTOR)
    reference, ours = torchrl_dqn(model), make_dqn_loss(model)
    hard = [HardUpdate(loss, value_network_update_interval=1) for loss in (reference, ours)]
    perturb_targets(reference, ours)
    td = transitions(8, VECTOR)
    assert_same(reference, ours, td, model.parameters())
    for updater in hard:  # copies online -> target in place
        updater.step()
    assert_same(reference, ours, td, model.parameters())

    # load_state_dict with other target values (written in place, or assigned: re-bound)
    other = make_dqn_loss(make_srl_model(VECTOR))
    perturb_targets(other)
    for assign in (False, True):
        ours.load_state_dict(other.state_dict(), assign=assign)
        reference.load_state_dict(other.state_dict(), assign=assign)
        assert_same(reference, ours, td, model.parameters())

    # dtype casts replace the leaves of both parameter sets: the loss follows them
    model.double(), reference.double(), ours.double()
    as_double = td.apply(lambda x: x.double() if x.is_floating_point() else x)
    assert_same(reference, ours, as_double, model.parameters())


def test_double_dqn_loss_falls_back_to_its_parameters_when_the_network_holds_others(
    transitions,
):
    torch.manual_seed(0)
    model = make_srl_model(VECTOR)
    reference, ours = torchrl_dqn(model), make_dqn_loss(model)
    td = transitions(8, VECTOR)
    ours(td.clone())
    # The model's modules now hold new Parameter objects; both losses keep computing with
    # value_network_params (the ones an optimiser built before holds).
    fresh = copy.deepcopy(make_srl_model(VECTOR).state_dict())
    model.load_state_dict(fresh, assign=True)
    assert_same(reference, ours, td, list(reference.value_network_params.values(True, True)))


def test_double_dqn_loss_keeps_dqn_loss_keys_and_options(transitions):
    model = make_srl_model(VECTOR)
    dqn = DoubleDQNLoss(model.q_network, action_space=model.action_spec, loss_function="l1")
    dqn.make_value_estimator(gamma=0.5)
    dqn.set_keys(priority="my_priority", reward="r")
    td = transitions(8, VECTOR)
    td["next", "r"] = td["next", "reward"] * 2
    out = dqn(td)
    assert set(out.keys()) == {"loss"} and "my_priority" in td.keys()
    assert ("next", "r") in dqn.in_keys
    assert dqn.double_dqn and dqn.delay_value


@pytest.mark.parametrize("modalities", [VECTOR, ("pixels", "track", "car")], ids=["vector", "all"])
def test_the_tensor_path_gives_the_tensordict_paths_loss_and_gradients_bitwise(
    modalities, transitions
):
    torch.manual_seed(0)
    model = make_srl_model(modalities)
    dqn = make_dqn_loss(model)
    assert dqn._tensor_layouts is not None
    perturb_targets(dqn)
    td = transitions(8, modalities)
    encoded = model.transition_encoder(td.clone())
    params = list(model.parameters())
    layouts = dqn._tensor_layouts
    for batch in (td, encoded):
        results = []
        for setting in (layouts, None):  # None: the networks' own modules
            dqn.__dict__["_tensor_layouts"] = setting
            copy_ = batch.clone()
            loss = dqn(copy_)["loss"]
            grads = torch.autograd.grad(loss, params, allow_unused=True, retain_graph=True)
            results.append((loss, copy_["td_error"], grads))
        dqn.__dict__["_tensor_layouts"] = layouts
        (loss, td_error, grads), (loss_ref, td_error_ref, grads_ref) = results
        assert torch.equal(loss, loss_ref) and torch.equal(td_error, td_error_ref)
        for g, g_ref in zip(grads, grads_ref, strict=True):
            assert (g is None) == (g_ref is None)
            assert g is None or torch.equal(g, g_ref)
