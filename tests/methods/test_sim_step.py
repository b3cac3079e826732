"""One ``sim`` update is one Adam step on eq. (9): L_RL + c_SRL sum_i c_i L_SRL_i."""

import copy

import torch

from tests.methods.agents import TERMS, make_updater
from torchrl_srl.objectives import make_dqn_loss, make_srl_terms, sum_losses

SRL_COEF = 0.3
COEFS = {name: 0.1 * (i + 1) for i, name in enumerate(TERMS)}  # distinct, so a swap shows
LR = 1e-3


def eq_9_gradients(model, batch) -> dict[str, torch.Tensor | None]:
    """d/d parameters of eq. (9) computed term by term, on a copy of ``model``, with no
    SRLLoss: the RL term re-encodes its batch, each SRL term reads embeddings written here."""
    model = copy.deepcopy(model)
    rl = sum_losses(make_dqn_loss(model)(batch.clone()))
    td = batch.clone()
    model.transition_encoder(td)
    terms = make_srl_terms(model, TERMS)
    srl = sum(COEFS[name] * sum_losses(term(td)) for name, term in terms.items())
    names, parameters = zip(*model.named_parameters(), strict=True)
    grads = torch.autograd.grad(rl + SRL_COEF * srl, parameters, allow_unused=True)
    return dict(zip(names, grads, strict=True))


def test_one_sim_update_is_an_adam_step_on_eq_9(fixed_batches):
    updater = make_updater("sim", srl_coef=SRL_COEF, coefs=COEFS, lr=LR)
    batch = fixed_batches.sample(16)
    expected = eq_9_gradients(updater.model, batch)
    assert expected["q_head.module.weight"] is not None  # the RL term reaches the Q head
    before = {name: p.detach().clone() for name, p in updater.model.named_parameters()}

    updater.run(fixed_batches, num_updates=1, batch_size=16)

    eps = updater.optimizer.defaults["eps"]
    beta1, beta2 = updater.optimizer.defaults["betas"]
    for name, parameter in updater.model.named_parameters():
        grad = expected[name]
        if grad is None:
            assert parameter.grad is None, name
            assert torch.equal(parameter.detach(), before[name]), name
            continue
        torch.testing.assert_close(parameter.grad, grad, msg=name)
        # Adam's first step from the gradient it was given: bias-corrected moments g and g^2.
        state = updater.optimizer.state[parameter]
        torch.testing.assert_close(state["exp_avg"], (1 - beta1) * parameter.grad)
        torch.testing.assert_close(state["exp_avg_sq"], (1 - beta2) * parameter.grad.square())
        step = LR * parameter.grad / (parameter.grad.abs() + eps)
        torch.testing.assert_close(parameter.detach(), before[name] - step, msg=name)
    assert updater.num_updates == 1
