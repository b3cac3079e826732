from collections import defaultdict

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.methods.agents import MODALITIES, TERMS
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods.updater import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.modules.encoders import bf16_convolutions
from torchrl_srl.objectives import PAPER_TERMS


def _updater(qfix_coef, seed=0):
    torch.manual_seed(seed)
    model = make_srl_model(MODALITIES)
    # A strong SRL pull, so that the representation (and with it Q) visibly moves.
    return Updater(model, "alt", terms=TERMS, srl_coef=5.0, qfix_coef=qfix_coef, lr=3e-3)


def _q_values(updater, experiences):
    with torch.no_grad():
        return updater.model.q_network(experiences.exclude("embedding").clone())["action_value"]


def test_alt_srl_phase_changes_q_values_much_less_with_qfix(replay):
    torch.manual_seed(1)
    experiences = replay.sample(32 * 16)
    changes = {}
    for qfix_coef in (0.0, 10.0):
        updater = _updater(qfix_coef)
        before = _q_values(updater, experiences)
        updater.srl_phase(experiences.clone(), 16, defaultdict(list))
        changes[qfix_coef] = (_q_values(updater, experiences) - before).abs().mean().item()
    assert changes[10.0] < 0.25 * changes[0.0], changes


def test_alt_rl_phase_uses_the_pre_drawn_batches(replay):
    updater = _updater(1.0)
    seen = defaultdict(list)
    for name in ("srl_phase_loss", "rl_loss"):
        loss = getattr(updater, name)
        original = loss.forward

        def recording(td, _original=original, _name=name):
            seen[_name].append(td["index"].clone())
            return _original(td)

        loss.forward = recording
    updater.run(replay, num_updates=5, batch_size=16)
    assert len(seen["srl_phase_loss"]) == len(seen["rl_loss"]) == 5
    for srl_batch, rl_batch in zip(seen["srl_phase_loss"], seen["rl_loss"], strict=True):
        assert torch.equal(srl_batch, rl_batch)
    assert updater.num_updates == 10  # 5 SRL updates, then 5 RL updates


def test_unknown_method_and_bad_settings_are_named():
    model = make_srl_model(MODALITIES)
    with pytest.raises(ValueError, match="unknown method 'dqn'"):
        Updater(model, "dqn")
    with pytest.raises(ValueError, match="target_update_interval"):
        Updater(model, "rl", target_update_interval=0)
    with pytest.raises(ValueError, match="needs at least one SRL term"):
        Updater(model, "sim")
    with pytest.raises(ValueError, match="compile must be true or false, got 'yes'"):
        Updater(model, "rl", compile="yes")
    with pytest.raises(
        ValueError, match=r"precision must be one of \('fp32', 'bf16'\), got 'fp16'"
    ):
        Updater(model, "rl", precision="fp16")


@pytest.mark.parametrize("scale", [0.05, 2.0])
def test_losses_learn_from_scaled_rewards_while_replay_keeps_eq_12(replay, scale):
    stored = replay[:]["next", "reward"].clone()
    updater = Updater(make_srl_model(MODALITIES), "rl", reward_scale=scale)
    torch.manual_seed(3)
    batch = updater.sample(replay, 32)
    torch.testing.assert_close(batch["next", "reward"], stored[batch["index"]] * scale)
    updater.run(replay, 2, 16)
    torch.testing.assert_close(replay[:]["next", "reward"], stored)  # storage untouched
    with pytest.raises(ValueError, match="reward_scale"):
        Updater(make_srl_model(MODALITIES), "rl", reward_scale=0.0)


@pytest.mark.slow
def test_compiled_updates_compute_what_eager_ones_do(replay):
    params = {}
    for compile_ in (False, True):
        torch.manual_seed(0)
        updater = Updater(make_srl_model(MODALITIES), "sim", terms=TERMS, compile=compile_)
        torch.manual_seed(1)  # the same replay draws
        updater.run(replay, 3, 16)
        params[compile_] = updater.model.state_dict()
    assert updater.compile_s > 0
    for name, value in params[False].items():
        torch.testing.assert_close(params[True][name], value, rtol=1e-4, atol=1e-5, msg=name)


@pytest.mark.parametrize("method", ["rl", "alt"])
def test_bf16_convolutions_stay_near_fp32_updates_and_leave_acting_in_fp32(method):
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(64))
    replay.extend(random_transitions(64).exclude("index"))  # pixels, track, car
    moves, losses = {}, {}
    for precision in ("fp32", "bf16"):
        torch.manual_seed(0)
        model = make_srl_model()
        start = [p.detach().clone() for p in model.parameters()]
        updater = Updater(model, method, terms=PAPER_TERMS, precision=precision)
        torch.manual_seed(1)  # the same replay draws
        losses[precision] = updater.run(replay, 3, 16)
        assert all(p.dtype == torch.float32 for p in model.parameters())
        moves[precision] = torch.cat(
            [(p.detach() - p0).flatten() for p, p0 in zip(model.parameters(), start, strict=True)]
        )
    assert losses["bf16"].keys() == losses["fp32"].keys()
    # Adam's steps are sign-like where gradients are tiny, so compare the whole move's direction.
    assert torch.nn.functional.cosine_similarity(moves["bf16"], moves["fp32"], dim=0) > 0.9
    assert losses["bf16"]["loss_rl"] == pytest.approx(losses["fp32"]["loss_rl"], rel=0.05)
    batch = random_transitions(4)
    assert model.encoder(batch)["embedding"].dtype == torch.float32
    with bf16_convolutions():  # the switch acts through this block only: outside it, fp32
        inside = model.encoder(batch.clone())["embedding"]
    outside = model.encoder(batch.clone())["embedding"]
    assert inside.dtype == torch.float32 and not torch.equal(inside, outside)


def test_replica_copies_the_coefficients_and_targets_but_shares_nothing():
    updater = _updater(qfix_coef=0.3)
    wanted = {name: 0.5 + i for i, name in enumerate(TERMS)}
    updater.set_coefs(wanted, qfix_coef=0.7)
    assert updater.sim_loss.coefs() == updater.srl_phase_loss.coefs() == wanted
    with torch.no_grad():
        updater.dqn.target_value_network_params.apply_(lambda p: p.add_(0.1))
    clone = updater.replica()
    assert clone.sim_loss.coefs() == clone.srl_phase_loss.coefs() == updater.sim_loss.coefs()
    assert float(clone.srl_phase_loss.qfix_coef) == pytest.approx(0.7)
    assert (clone.dqn.target_value_network_params == updater.dqn.target_value_network_params).all()
    shared = set(map(id, clone.model.parameters())) & set(map(id, updater.model.parameters()))
    assert not shared


def test_gradients_are_clipped_to_max_grad_norm_before_the_step(replay):
    updater = Updater(make_srl_model(MODALITIES), "sim", terms=TERMS, max_grad_norm=1e-3)
    updater.run(replay, num_updates=1, batch_size=16)
    grads = [p.grad for p in updater.optimizer.param_groups[0]["params"] if p.grad is not None]
    total = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
    assert total.item() == pytest.approx(1e-3, rel=1e-3)


def test_rl_updates_of_alt_leave_the_srl_heads_where_the_srl_phase_put_them(fixed_batches):
    # Adam would keep moving a parameter on its momentum if its gradient were zeroed instead of
    # unset: the RL phase would then shift the heads the RL term does not reach.
    updater = _updater(qfix_coef=1.0)
    batches = updater.srl_phase(fixed_batches.sample(32), 16, defaultdict(list))
    heads = ("decoders.", "reward_head.", "forward_head.", "inverse_head.")
    after_srl = {
        name: p.detach().clone()
        for name, p in updater.model.named_parameters()
        if name.startswith(heads)
    }
    updater.rl_phase(batches, defaultdict(list))
    for name, p in updater.model.named_parameters():
        if name in after_srl:
            assert torch.equal(p, after_srl[name]), name
