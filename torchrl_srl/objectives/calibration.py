"""Choosing the per-term weights c_i of eq. (9)/(10) by the paper's rule (§III-A).

"They were chosen once, such that the 2-norms of the gradients of the loss terms with respect
to the embedding vector are of the same order of magnitude during the early stages of learning."

:func:`calibrate_coefficients` measures, for each representation-shaping SRL term, the 2-norm of
d L_i / d (embedding, next embedding) over the batch, averaged over a few early batches, and sets
c_i = reference / norm_i. The reference is the RL term's norm when the loss has an RL term:
every weighted SRL term then has the RL term's gradient norm, so that c_SRL = 0.5 makes "the
2-norms of the gradients of the SRL terms [...] about half that of the reinforcement learning
term" (§V). Without an RL term (pre-training on SRL alone) it is the median of the SRL norms.
It prints the measured norms and the chosen c_i.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Mapping, Sequence

import torch
from tensordict import TensorDictBase

from torchrl_srl.objectives.composition import SRLLoss, sum_losses


def embedding_gradient_norm(loss: torch.Tensor, embeddings: Sequence[torch.Tensor]) -> float:
    """||d loss / d embeddings||_2 over all of ``embeddings`` together (0 when none reaches them).

    Keeps the graph, so that several losses can be differentiated on the same embeddings.

    >>> embedding = torch.ones(2, 3, requires_grad=True)
    >>> embedding_gradient_norm((2 * embedding).sum(), [embedding])  # sqrt(6 * 2^2)
    4.898979...
    """
    grads = torch.autograd.grad(loss, embeddings, retain_graph=True, allow_unused=True)
    return float(sum(g.pow(2).sum() for g in grads if g is not None) ** 0.5)


def embedding_gradient_norms(loss: SRLLoss, batches: Iterable[TensorDictBase]) -> dict[str, float]:
    """Mean over ``batches`` of ||d L_name / d (embedding, next embedding)||_2 per term.

    The unweighted terms are differentiated; probe-only terms (no gradient reaches the
    embedding by construction) are left out. The RL term appears as ``"rl"`` when present.
    """
    sums: dict[str, float] = {}
    count = 0
    for batch in batches:
        td = batch.copy()
        loss.transition_encoder(td)
        embeddings = [td.get(k) for k in loss.transition_encoder.out_keys]
        values = {
            name: sum_losses(term(td))
            for name, term in loss.terms.items()
            if not getattr(term, "probe", False)
        }
        if loss.rl_loss is not None:  # it reads the embeddings td holds: differentiated here
            values["rl"] = sum_losses(loss.rl_loss(td.copy()))
        for name, value in values.items():
            sums[name] = sums.get(name, 0.0) + embedding_gradient_norm(value, embeddings)
        count += 1
    if count == 0:
        raise ValueError("embedding_gradient_norms needs at least one batch")
    return {name: total / count for name, total in sums.items()}


def reference_coefficients(norms: Mapping[str, float]) -> dict[str, float]:
    """c_i = reference / norm_i for each SRL term of ``norms`` (term -> embedding-gradient norm,
    the RL term as ``"rl"``), the reference being the RL term's norm, or without one (or a zero
    one) the median of the SRL norms. Terms of norm 0 are left out (nothing to scale).

    >>> reference_coefficients({"rl": 2.0, "slowness": 4.0, "diversity": 1.0})
    {'slowness': 0.5, 'diversity': 2.0}
    >>> reference_coefficients({"slowness": 4.0, "diversity": 1.0, "inverse": 2.0})  # median 2
    {'slowness': 0.5, 'diversity': 2.0, 'inverse': 1.0}
    """
    srl = {name: norm for name, norm in norms.items() if name != "rl" and norm > 0}
    if not srl:
        return {}
    reference = norms.get("rl") or statistics.median(srl.values())
    return {name: reference / norm for name, norm in srl.items()}


def calibrate_coefficients(
    loss: SRLLoss,
    batches: Iterable[TensorDictBase],
    *,
    apply: bool = True,
    printer: Callable[[str], None] | None = print,
) -> dict[str, float]:
    """Choose c_i so that every SRL term's embedding-gradient norm equals the RL term's (or their
    median without an RL term).

    Returns the chosen c_i (probe-only terms keep their current value) and, with ``apply``,
    writes them into ``loss``. ``printer`` receives one line per term (``None``: silent).

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> from torchrl_srl.objectives import SRLLoss, make_dqn_loss, make_srl_terms
    >>> model = make_srl_model(("track", "car"))
    >>> sim = SRLLoss(
    ...     model.transition_encoder, make_srl_terms(model, ["slowness"]), rl_loss=make_dqn_loss(model)
    ... )
    >>> batches = [random_transitions(16, ("track", "car"), seed=s) for s in range(2)]
    >>> coefs = calibrate_coefficients(sim, batches, printer=None)
    >>> norms = embedding_gradient_norms(sim, batches)
    >>> round(coefs["slowness"] * norms["slowness"] / norms["rl"], 6)  # now of the RL term's size
    1.0
    """
    norms = embedding_gradient_norms(loss, batches)
    zero = [name for name, norm in norms.items() if name != "rl" and norm == 0.0]
    if zero:
        raise ValueError(
            f"terms {zero} send no gradient to the embedding on these batches; "
            "cannot scale them (probe them, or calibrate on other batches)"
        )
    chosen = loss.coefs()
    chosen.update(reference_coefficients(norms))
    if apply:
        loss.set_coefs(**chosen)
    if printer is not None:
        printer(f"{'term':<22}{'|dL/ds|':>12}{'c_i':>12}{'c_i |dL/ds|':>14}")
        for name, norm in norms.items():
            if name == "rl":  # unweighted in eq. (9): shown for comparison
                printer(f"{name:<22}{norm:>12.4g}{'-':>12}{norm:>14.4g}")
            else:
                coef = chosen[name]
                printer(f"{name:<22}{norm:>12.4g}{coef:>12.4g}{coef * norm:>14.4g}")
    return chosen
