"""Weighted compositions of the losses: eq. (9) ``sim`` and eq. (10) ``alt``.

    L_sim = L_RL + c_SRL (c_1 L_SRL_1 + ... + c_n L_SRL_n)                     (9)
    L_alt = c_Qfix L_Qfix + c_SRL (c_1 L_SRL_1 + ... + c_n L_SRL_n)             (10)

:class:`SRLLoss` computes the embeddings of a batch once (one :class:`TransitionEncoder` call)
and evaluates every term on them. It returns one ``loss_<name>`` entry per weighted term; the
caller sums the entries whose name starts with ``"loss"`` (:func:`sum_losses`). Being one
``nn.Module`` that holds every network, its ``parameters()`` lists each shared parameter once,
so ``Adam(srl_loss.parameters())`` is the one optimiser of eq. (9)/(10).

Also here: :func:`make_dqn_loss` (double DQN on the model's Q-network), :func:`sum_losses` and
:func:`unique_parameters`; the SRL terms by name are in :mod:`.registry`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.objectives import DQNLoss, LossModule

from torchrl_srl.modules.embedding import TransitionEncoder
from torchrl_srl.modules.model import SRLModel, reading_embedding
from torchrl_srl.objectives.common import SRLLossBase
from torchrl_srl.objectives.dqn import DoubleDQNLoss
from torchrl_srl.objectives.qfix import QFixLoss

#: Discount factor of the appendix.
PAPER_GAMMA = 0.95


def sum_losses(losses: TensorDictBase) -> torch.Tensor:
    """The sum of every entry whose name starts with ``"loss"`` (TorchRL's convention)."""
    total = 0  # replaced by the first entry: no extra ``0 + x`` op in the graph
    for key, value in losses.items():
        if key.startswith("loss"):
            total = value if isinstance(total, int) else total + value
    return total


def unique_parameters(*modules: nn.Module) -> list[nn.Parameter]:
    """Parameters of ``modules``, each listed once (by identity), for one optimiser."""
    return list({id(p): p for p in itertools.chain(*(m.parameters() for m in modules))}.values())


def make_dqn_loss(
    model: SRLModel,
    *,
    gamma: float = PAPER_GAMMA,
    loss_function: str = "l2",
    torchrl_fast_paths: bool = True,
) -> DQNLoss:
    """Double DQN (eq. 2) on ``model.q_network``, with a target encoder and Q head: TorchRL's
    ``DQNLoss`` without its redundant parameter swaps (:class:`DoubleDQNLoss`), or TorchRL's
    own ``DQNLoss(double_dqn=True, delay_value=True)`` (``torchrl_fast_paths=False``). Its value
    network reads the embedding a batch holds (:func:`~torchrl_srl.modules.model.reading_embedding`):
    ``SRLLoss`` hands it batches it has embedded. A batch that carries an acting policy's
    ``embedding`` along (computed without gradient) drops it first: the train loop stores no
    policy outputs in replay.

    Build ``HardUpdate``/``SoftUpdate`` on the returned loss (it owns the target parameters).
    """
    stock = dict(double_dqn=True, delay_value=True) if not torchrl_fast_paths else {}
    loss = (DQNLoss if stock else DoubleDQNLoss)(
        reading_embedding(model.q_network),
        action_space=model.action_spec,
        loss_function=loss_function,
        **stock,
    )
    loss.make_value_estimator(gamma=gamma)
    return loss


class SRLLoss(LossModule):
    """Eq. (9) with ``rl_loss`` (``sim``), eq. (10) with ``qfix`` (the SRL phase of ``alt``), or
    the SRL terms alone (pre-training), all on one shared encoder.

    Forward: embeds the batch once with ``transition_encoder`` (on a shallow copy; the input
    tensordict only receives the RL loss's priority entry, e.g. DQN's ``td_error``) when a term,
    Q-fix or the RL loss itself (one whose networks read the embedding key, e.g. ``SACLoss``
    with heads on the embedding) reads the embeddings, then returns ``loss_rl`` (the RL loss's ``loss*`` entries summed), ``loss_qfix`` = c_Qfix L_Qfix,
    and for each SRL term ``loss_<name>`` = c_SRL c_name L_name, plus the unweighted values as
    detached ``raw_<name>`` metrics. A term whose weight is 0 (c_Qfix = 0, c_name = 0) has no
    ``loss_`` entry: it reaches no parameter, so an optimiser step leaves the parameters only it
    reaches bitwise unchanged. An RL loss that returns several entries (SAC: actor,
    critic, alpha, entropy) also has each as a detached ``rl_<entry>`` metric. A probe-only
    term is weighted by c_name alone (it does not shape the representation, so c_SRL, the
    representation trade-off, does not apply).

    With the RL term alone and a Q-network that encodes (:func:`make_dqn_loss`'s) nothing reads
    ``("next", "embedding")`` with a gradient, so the batch is handed on without embeddings and
    the RL loss encodes what it needs itself (s_t with gradient, s_t+1 without): one batched
    call would also run the backward pass through the next half of the batch, only to find no
    gradient.

    Coefficients are buffers: ``srl_coef``, ``qfix_coef`` (assignable, e.g. ``loss.srl_coef =
    0.1``) and ``coef_<name>`` (:meth:`set_coefs`).

    Args:
        transition_encoder: writes ``embedding`` and ``("next", "embedding")``.
        terms: name -> SRL LossModule (names must be identifiers).
        coefs: name -> c_name (default 1 for every term).
        srl_coef: c_SRL.
        rl_loss: e.g. :func:`make_dqn_loss`; its value network reads the embeddings the batch
            holds when it reads ``embedding`` where present (``make_dqn_loss``'s does) or reads
            the embedding key only (SAC's heads); any other encodes for itself.
        qfix: a :class:`QFixLoss`; qfix_coef: c_Qfix.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> from torchrl_srl.objectives import make_dqn_loss, make_srl_terms, sum_losses
    >>> model = make_srl_model(("track", "car"))
    >>> terms = make_srl_terms(model, ["slowness", "diversity"])
    >>> sim = SRLLoss(model.transition_encoder, terms, srl_coef=0.5, rl_loss=make_dqn_loss(model))
    >>> losses = sim(random_transitions(8, ("track", "car")))
    >>> sorted(k for k in losses.keys() if k.startswith("loss"))
    ['loss_diversity', 'loss_rl', 'loss_slowness']
    >>> sum_losses(losses).backward()  # eq. (9); one optimiser over sim.parameters()
    """

    _schedulable_buffers = frozenset({"srl_coef", "qfix_coef"})

    def __init__(
        self,
        transition_encoder: TransitionEncoder,
        terms: Mapping[str, LossModule],
        *,
        coefs: Mapping[str, float] | None = None,
        srl_coef: float = 1.0,
        rl_loss: LossModule | None = None,
        qfix: QFixLoss | None = None,
        qfix_coef: float = 1.0,
    ) -> None:
        super().__init__()
        bad = [n for n in terms if not n.isidentifier()]
        if bad:
            raise ValueError(f"term names must be identifiers, got {bad}")
        coefs = dict(coefs or {})
        stray = set(coefs) - set(terms)
        if stray:
            raise ValueError(f"coefs name unknown terms {sorted(stray)} (terms: {list(terms)})")
        if not terms and rl_loss is None and qfix is None:
            raise ValueError("SRLLoss needs at least one term, an rl_loss or a qfix loss")
        self.transition_encoder = transition_encoder
        self.terms = nn.ModuleDict(dict(terms))
        self.rl_loss = rl_loss
        self.qfix = qfix
        self.register_coeff_buffer("srl_coef", float(srl_coef))
        self.register_coeff_buffer("qfix_coef", float(qfix_coef))
        for name in terms:
            self.register_coeff_buffer(f"coef_{name}", float(coefs.get(name, 1.0)))
        reads_embedding = rl_loss is not None and bool(
            set(transition_encoder.out_keys) & set(rl_loss.in_keys)
        )
        self._embeds = bool(terms) or qfix is not None or reads_embedding
        self.__dict__["_weights_cache"] = (None, None, None)

    @property
    def in_keys(self):
        keys = list(self.transition_encoder.in_keys)
        for module in (*self.terms.values(), self.rl_loss, self.qfix):
            if module is not None:
                keys.extend(module.in_keys)
        produced = set(self.transition_encoder.out_keys)
        return [k for k in dict.fromkeys(keys) if k not in produced]

    @property
    def out_keys(self):
        keys = ["loss_rl"] if self.rl_loss is not None else []
        keys += ["loss_qfix"] if self.qfix is not None else []
        return keys + [f"loss_{name}" for name in self.terms]

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def coefs(self) -> dict[str, float]:
        """c_name per term."""
        return {name: getattr(self, f"coef_{name}").item() for name in self.terms}

    def set_coefs(self, **coefs: float) -> None:
        """Set c_name in place (keeps device and dtype)."""
        for name, value in coefs.items():
            if name not in self.terms:
                raise ValueError(f"unknown term {name!r} (terms: {list(self.terms)})")
            getattr(self, f"coef_{name}").fill_(float(value))

    def term_weight(self, name: str) -> torch.Tensor:
        """The total weight of term ``name``: c_SRL c_name, or c_name for a probe-only term."""
        coef = getattr(self, f"coef_{name}")
        return coef if getattr(self.terms[name], "probe", False) else self.srl_coef * coef

    def _weights(self) -> dict[str, tuple[torch.Tensor, bool]]:
        """name -> (:meth:`term_weight`, whether it is 0), and c_Qfix's, for one forward.

        Kept while the coefficient buffers stay the same tensors at the same version (setting
        a coefficient, in place or by assignment, changes one): the product of the same
        buffers is the same number, and the forward then spares a multiplication and a
        ``.item()`` per term.
        """
        buffers = (self.srl_coef, self.qfix_coef, *(self._buffers[f"coef_{n}"] for n in self.terms))
        key = tuple((id(b), b._version) for b in buffers)
        cached_key, weights, _ = self._weights_cache
        if cached_key != key:
            weights = {name: self.term_weight(name) for name in self.terms}
            weights = {name: (w, w.item() == 0) for name, w in weights.items()}
            weights["qfix"] = (self.qfix_coef, self.qfix_coef.item() == 0)
            # The buffers are kept with it, so that no other tensor takes one of their ids.
            self.__dict__["_weights_cache"] = (key, weights, buffers)
        return weights

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        # DoubleDQNLoss writes nothing but its priority into its input: with nothing to embed it
        # can have the input itself (no copy, no priority to hand back).
        direct = not self._embeds and type(self.rl_loss) is DoubleDQNLoss
        td = tensordict if direct else tensordict.copy()
        if self._embeds:
            self.transition_encoder(td)
        out = {}
        weights = self._weights()
        # td now holds the embeddings just written from its own observations: the RL loss's and
        # Q-fix's Q-network read them (one encoder call per batch) instead of encoding again.
        if self.rl_loss is not None:
            rl_out = self.rl_loss(td)
            out["loss_rl"] = sum_losses(rl_out)
            if len(rl_out.keys()) > 1:  # e.g. SAC's actor, critic and alpha parts
                out.update({f"rl_{k}": v.detach() for k, v in rl_out.items()})
            priority = getattr(self.rl_loss.tensor_keys, "priority", None)
            if not direct and priority is not None and priority in td.keys(True):
                tensordict.set(priority, td.get(priority))
        # A term weighted 0 is left out of the graph: its parameters then get no gradient
        # (None, not zeros), so Adam's momentum cannot keep moving them (c_Qfix = 0, the
        # paper's "alt without Q-fix", must leave the Q head where the RL phase left it).
        if self.qfix is not None and not weights["qfix"][1]:
            out["loss_qfix"] = self.qfix_coef * _term_value(self.qfix, td)
        for name, term in self.terms.items():
            weight, zero = weights[name]
            if zero:
                with torch.no_grad():
                    out[f"raw_{name}"] = _term_value(term, td)
                continue
            value = _term_value(term, td)
            out[f"loss_{name}"] = weight * value
            out[f"raw_{name}"] = value.detach()
        return TensorDict(out, batch_size=[])


def _term_value(term: LossModule, tensordict: TensorDictBase) -> torch.Tensor:
    """A term's loss: ``loss_value`` for our terms (no module call or output tensordict, inside
    SRLLoss's own loss context), the sum of its ``loss*`` entries for any other LossModule."""
    if isinstance(term, SRLLossBase):
        return term.loss_value(tensordict)
    return sum_losses(term(tensordict))
