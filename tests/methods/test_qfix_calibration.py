"""calibrate_qfix_coef: c_Qfix = ||dL_RL/ds|| / ||dL_Qfix/ds||, measured on a copy of the agent
after one SRL phase without Q-fix (§V), leaving the agent itself untouched."""

from collections import defaultdict

import pytest
import torch

from tests.methods.agents import make_updater
from torchrl_srl.methods import calibrate_qfix_coef
from torchrl_srl.objectives import embedding_gradient_norms, sum_losses


def agent_state(updater) -> dict[str, torch.Tensor]:
    state = dict(updater.model.state_dict())
    state.update(updater.dqn.target_value_network_params.flatten_keys(".").items())
    return {key: value.clone() for key, value in state.items()}


def calibrate(fixed_batches, **settings):
    updater = make_updater("alt", qfix_coef=1.0, srl_coef=1.0, **settings)
    return updater, calibrate_qfix_coef(updater, fixed_batches.sample(8 * 16), batch_size=16)


def test_qfix_coef_is_the_ratio_of_the_embedding_gradient_norms(fixed_batches):
    updater = make_updater("alt", qfix_coef=1.0, srl_coef=1.0, lr=1e-5)
    before = agent_state(updater)
    experiences = fixed_batches.sample(8 * 16)
    coef, rl_norm, qfix_norm = calibrate_qfix_coef(updater, experiences.clone(), batch_size=16)
    assert coef == pytest.approx(rl_norm / qfix_norm)
    # A tiny SRL phase leaves the RL gradient as it is on the agent: the same norm as the
    # coefficient calibration's measure of the RL term, on the same batches.
    reference = embedding_gradient_norms(updater.rl_loss, experiences.split(16))["rl"]
    assert rl_norm == pytest.approx(reference, rel=1e-3)
    after = agent_state(updater)
    assert all(torch.equal(after[key], value) for key, value in before.items())
    assert float(updater.srl_phase_loss.qfix_coef) == 1.0  # the caller decides to apply it
    assert updater.optimizer.state == {} and updater.num_updates == 0


def test_a_larger_drift_of_q_during_the_srl_phase_gives_a_smaller_qfix_coef(fixed_batches):
    # Q-fix's gradient grows with how far Q drifted from its snapshot, here set by Adam's step.
    _, (small_drift_coef, small_rl, small_qfix) = calibrate(fixed_batches, lr=1e-4)
    _, (large_drift_coef, large_rl, large_qfix) = calibrate(fixed_batches, lr=1e-3)
    assert large_qfix > 5 * small_qfix
    assert large_rl == pytest.approx(small_rl, rel=0.2)
    assert large_drift_coef < small_drift_coef / 5


def test_an_srl_phase_that_leaves_q_unchanged_cannot_calibrate(fixed_batches):
    with pytest.raises(ValueError, match="left the Q-values unchanged"):
        calibrate_qfix_coef(
            make_updater("alt", srl_coef=0.0), fixed_batches.sample(4 * 16), batch_size=16
        )


def test_the_qfix_norm_is_measured_after_an_srl_phase_without_q_fix(fixed_batches):
    # The drift Q-fix has to counter is the one an SRL phase causes without it, whatever the
    # agent's own c_Qfix: here 1, against a phase with c_Qfix = 0 run by hand on a replica.
    updater = make_updater("alt", qfix_coef=1.0, srl_coef=1.0, lr=1e-3)
    experiences = fixed_batches.sample(8 * 16)
    *_, qfix_norm = calibrate_qfix_coef(updater, experiences.clone(), batch_size=16)
    drifted = updater.replica()
    drifted.set_coefs({}, qfix_coef=0.0)
    norms = []
    for batch in drifted.srl_phase(experiences.clone(), 16, defaultdict(list)):
        td = batch.copy()
        drifted.model.transition_encoder(td)
        loss = sum_losses(drifted.qfix(td))  # through the embedding td holds
        (grad,) = torch.autograd.grad(loss, td["embedding"])
        norms.append(grad.norm().item())
    assert qfix_norm == pytest.approx(sum(norms) / len(norms), rel=1e-5)
