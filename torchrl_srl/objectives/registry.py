"""The SRL terms by name (``srl.terms``): the one place a term is registered.

Each entry says how to build the term on an :class:`~torchrl_srl.modules.SRLModel` and whether a
model can have it (an auto-encoding term needs its modality's decoder). A new term is its own
module plus one :func:`register_srl_term` call here (or in user code, before the config is read).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from torchrl_srl.modules.heads import RECONSTRUCTION_TARGETS
from torchrl_srl.modules.model import SRLModel
from torchrl_srl.objectives.autoencoding import AutoEncodingLoss
from torchrl_srl.objectives.diversity import DiversityLoss
from torchrl_srl.objectives.forward_dynamics import ForwardDynamicsLoss
from torchrl_srl.objectives.inverse_dynamics import InverseDynamicsLoss
from torchrl_srl.objectives.reward_prediction import RewardPredictionLoss
from torchrl_srl.objectives.slowness import SlownessLoss
from torchrl_srl.registry import Registry

log = logging.getLogger(__name__)

#: The paper's SRL terms (§II-B..E with pixels and track auto-encoded, §IV).
PAPER_TERMS: tuple[str, ...] = (
    "autoencoding_pixels",
    "autoencoding_track",
    "reward_prediction",
    "slowness",
    "diversity",
    "inverse_dynamics",
    "forward_dynamics",
)


def _any_model(model: SRLModel) -> bool:
    return True


@dataclass(frozen=True)
class SRLTerm:
    """How to build one SRL term.

    ``build(model, **options)`` returns the LossModule on ``model``'s heads; ``options`` are the
    term's constructor keywords (``probe`` always among them). ``supported(model)`` says whether
    ``model`` has what the term reads.
    """

    build: Callable[..., LossModule]
    supported: Callable[[SRLModel], bool] = _any_model


SRL_TERMS: Registry[SRLTerm] = Registry("SRL term")


def register_srl_term(
    name: str,
    build: Callable[..., LossModule],
    *,
    supported: Callable[[SRLModel], bool] = _any_model,
) -> SRLTerm:
    """Register a term under ``name`` (what ``srl.terms`` and :func:`make_srl_terms` accept)."""
    return SRL_TERMS.register(name, SRLTerm(build, supported))


def _autoencoding(modality: str) -> SRLTerm:
    return SRLTerm(
        lambda model, **options: AutoEncodingLoss(
            model.decoders[modality], modality=modality, **options
        ),
        lambda model: modality in model.decoders,
    )


for _modality in RECONSTRUCTION_TARGETS:
    SRL_TERMS.register(f"autoencoding_{_modality}", _autoencoding(_modality))
register_srl_term(
    "reward_prediction", lambda model, **options: RewardPredictionLoss(model.reward_head, **options)
)
register_srl_term("slowness", lambda model, **options: SlownessLoss(**options))
register_srl_term("diversity", lambda model, **options: DiversityLoss(**options))
register_srl_term(
    "inverse_dynamics",
    lambda model, **options: InverseDynamicsLoss(
        model.inverse_head, actions=model.action.kind, **options
    ),
)
register_srl_term(
    "forward_dynamics", lambda model, **options: ForwardDynamicsLoss(model.forward_head, **options)
)


def supported_terms(names: Iterable[str], model: SRLModel) -> list[str]:
    """The registered ``names`` that ``model`` can have, in order; logs each one dropped.

    Unknown names raise (listing the registered ones): a typo is an error, a term whose modality
    the env lacks is not.
    """
    kept = []
    for name in names:
        if SRL_TERMS.get(name).supported(model):
            kept.append(name)
        else:
            log.warning("dropping SRL term %s: the model lacks what it reads", name)
    return kept


def make_srl_terms(
    model: SRLModel,
    names: Sequence[str] | None = None,
    *,
    probe: Iterable[str] = (),
    options: Mapping[str, Mapping[str, Any]] | None = None,
    embedding_keys: Sequence[NestedKey] | None = None,
) -> dict[str, LossModule]:
    """The SRL LossModules named in ``names`` on the heads of ``model``.

    ``names`` defaults to the paper's terms the model supports (auto-encoding terms exist only
    for the modalities it reconstructs). ``probe`` names terms built in probe-only mode;
    ``options`` maps a term to extra constructor keywords (e.g. ``{"forward_dynamics":
    {"detach_target": True}}``). The terms read the embeddings under ``embedding_keys`` (root,
    next), by default the model's ``transition_encoder.out_keys``.

    >>> from torchrl_srl.modules import make_srl_model
    >>> terms = make_srl_terms(make_srl_model(("track", "car")), probe=["diversity"])
    >>> list(terms)
    ['autoencoding_track', 'reward_prediction', 'slowness', 'diversity', 'inverse_dynamics', 'forward_dynamics']
    >>> terms["diversity"].probe
    True
    """
    if names is None:
        names = [n for n in PAPER_TERMS if SRL_TERMS.get(n).supported(model)]
    offered = SRL_TERMS.names()
    unsupported = [n for n in names if not SRL_TERMS.get(n).supported(model)]
    if unsupported:
        can_have = [n for n in offered if SRL_TERMS.get(n).supported(model)]
        raise ValueError(f"this model cannot have SRL terms {unsupported}: it offers {can_have}")
    probe, options = set(probe), dict(options or {})
    for what, stray in (("probe", probe - set(names)), ("options", set(options) - set(names))):
        if stray:
            raise ValueError(f"{what} names terms {sorted(stray)} that are not built ({names})")
    terms = {
        name: SRL_TERMS.get(name).build(model, probe=name in probe, **options.get(name, {}))
        for name in names
    }
    emb, next_emb = embedding_keys or model.transition_encoder.out_keys
    for term in terms.values():
        fields = term.tensor_keys.__dataclass_fields__
        renames = {
            k: v for k, v in (("embedding", emb), ("next_embedding", next_emb)) if k in fields
        }
        if renames:
            term.set_keys(**renames)
    return terms
