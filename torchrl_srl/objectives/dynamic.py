"""The paper's rule for the c_i applied while learning: dynamic loss scaling (§V's future work).

The paper chooses each c_i once, "such that the 2-norms of the gradients of the loss terms with
respect to the embedding vector are of the same order of magnitude during the early stages of
learning", and closes §V with "adapting the scale of the individual loss terms dynamically [26]
could be useful future work". :class:`DynamicLossScaling` does that with the same measurement
as :func:`~torchrl_srl.objectives.calibrate_coefficients`: every ``refresh_every`` updates it
measures each SRL term's embedding-gradient 2-norm (unweighted) and the RL term's on the
update's batch, keeps exponential moving averages of them over about ``horizon`` updates, and
sets c_i = average RL norm / average norm_i (without an RL term: their median / norm_i). Only
gradients with respect to the embeddings are taken, so a measurement costs about one forward
pass of the encoder and terms plus a backward pass through the heads, once every
``refresh_every`` updates.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from tensordict import TensorDictBase

from torchrl_srl.objectives.calibration import embedding_gradient_norms, reference_coefficients
from torchrl_srl.objectives.composition import SRLLoss


class DynamicLossScaling:
    """Keep the c_i of ``loss`` (and of whatever ``apply`` sets) at the paper's rule while
    learning.

    Args:
        loss: the composition to measure (its terms, and its RL term as the reference when it
            has one); by default its own c_i are set.
        refresh_every: updates between measurements (``observe`` calls that count).
        horizon: updates the moving averages span: each measurement weighs
            ``refresh_every / horizon`` (1: no averaging).
        apply: receives the new c_i (default ``loss.set_coefs(**coefs)``), e.g. an updater's
            ``set_coefs``, which sets them on every composition it owns.

    Call :meth:`observe` with each update's batch; it returns the new c_i when it refreshed
    them, else None. ``state_dict`` holds the averages and the count, so that a resumed run
    goes on with the same scaling.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> from torchrl_srl.objectives import SRLLoss, make_dqn_loss, make_srl_terms
    >>> model = make_srl_model(("track", "car"))
    >>> sim = SRLLoss(
    ...     model.transition_encoder, make_srl_terms(model, ["slowness"]), rl_loss=make_dqn_loss(model)
    ... )
    >>> scaling = DynamicLossScaling(sim, refresh_every=2, horizon=4)
    >>> [scaling.observe(random_transitions(16, ("track", "car"), seed=s)) is None for s in range(4)]
    [True, False, True, False]
    >>> norms = scaling.averages  # the slowness term, weighted, now has the RL term's norm
    >>> round(sim.coefs()["slowness"] * norms["slowness"] / norms["rl"], 6)
    1.0
    """

    def __init__(
        self,
        loss: SRLLoss,
        *,
        refresh_every: int = 100,
        horizon: int = 2000,
        apply: Callable[[Mapping[str, float]], None] | None = None,
    ) -> None:
        for name, value in (("refresh_every", refresh_every), ("horizon", horizon)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        if horizon < refresh_every:
            raise ValueError(
                f"horizon ({horizon}) must be >= refresh_every ({refresh_every}): an average "
                "spans at least one measurement"
            )
        self.loss = loss
        self.refresh_every = refresh_every
        self.horizon = horizon
        self.apply = apply or (lambda coefs: loss.set_coefs(**coefs))
        self.averages: dict[str, float] = {}
        self.updates = 0

    def observe(self, batch: TensorDictBase) -> dict[str, float] | None:
        """Count one update; every ``refresh_every``-th, measure on ``batch`` and set the c_i
        (returned). The first measurement starts the averages, unless :meth:`seed` did."""
        self.updates += 1
        if self.updates % self.refresh_every:
            return None
        norms = embedding_gradient_norms(self.loss, [batch])
        weight = self.refresh_every / self.horizon
        for name, norm in norms.items():
            previous = self.averages.get(name)
            self.averages[name] = (
                norm if previous is None else ((1 - weight) * previous + weight * norm)
            )
        return self._set()

    def seed(self, norms: Mapping[str, float]) -> None:
        """Start the averages at ``norms`` (e.g. a first calibration's, over several batches)."""
        self.averages = dict(norms)

    def _set(self) -> dict[str, float]:
        coefs = reference_coefficients(self.averages)
        if coefs:
            self.apply(coefs)
        return coefs

    def state_dict(self) -> dict:
        return {"averages": dict(self.averages), "updates": self.updates}

    def load_state_dict(self, state: Mapping) -> None:
        self.averages = dict(state["averages"])
        self.updates = int(state["updates"])
