"""SRL terms with fresh heads for any TorchRL agent: :func:`make_srl_terms_for`.

The way to add SRL to another agent whose encoder writes an embedding: wrap the encoder in a
:class:`~torchrl_srl.modules.TransitionEncoder`, build the terms here for the env's action spec
and combine them with :class:`~torchrl_srl.objectives.SRLLoss`. Each term holds its head, so the
terms' ``parameters()`` (or ``SRLLoss.parameters()``) are what the optimiser needs. The terms
come from the registry (:mod:`.registry`), as on the paper's model.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from tensordict.utils import NestedKey, unravel_key
from torch import nn
from torchrl.data import TensorSpec
from torchrl.objectives import LossModule

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.modules.heads import action_input, add_srl_heads
from torchrl_srl.objectives.registry import PAPER_TERMS, make_srl_terms

_AUTOENCODING = "autoencoding_"
#: The terms any agent can have: none needs more than embeddings, actions and rewards.
AGENT_TERMS: tuple[str, ...] = tuple(n for n in PAPER_TERMS if not n.startswith(_AUTOENCODING))


class SRLHeads(nn.Module):
    """The SRL heads (``decoders``, ``reward_head``, ``forward_head``, ``inverse_head``) for one
    action spec and embedding, with ``action``: what the registry's term builders read."""

    def __init__(
        self,
        action_spec: TensorSpec,
        *,
        embedding_dim: int,
        embedding_key: NestedKey,
        action_key: NestedKey,
        reconstruct: Sequence[str],
    ) -> None:
        super().__init__()
        self.action = action_input(action_spec)
        add_srl_heads(
            self,
            self.action,
            embedding_dim=embedding_dim,
            embedding_key=embedding_key,
            action_key=action_key,
            reconstruct=reconstruct,
        )


def make_srl_terms_for(
    action_spec: TensorSpec,
    *,
    embedding_dim: int,
    terms: Sequence[str] = AGENT_TERMS,
    embedding_key: NestedKey = EMBEDDING_KEY,
    action_key: NestedKey = "action",
    probe: Iterable[str] = (),
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, LossModule]:
    """SRL terms, with freshly built heads, for any agent's embedding and action spec.

    Args:
        action_spec: the env's ``action_spec``: ``Categorical``/``OneHot`` (heads take the
            action one-hot, inverse dynamics classifies it) or a floating ``Bounded`` (heads
            take the action vector, inverse dynamics regresses it).
        embedding_dim: the size of the embedding the agent's encoder writes.
        terms: which terms, any of :data:`PAPER_TERMS`; ``autoencoding_pixels`` /
            ``autoencoding_track`` reconstruct this project's ``pixels`` / ``track``
            observations, the others need nothing but the embedding, action and reward.
        embedding_key: where the encoder (through :class:`TransitionEncoder`) writes the
            embedding; the next embedding is read at ``("next", embedding_key)``.
        action_key: where the transitions hold the action taken.
        probe, options: as for :func:`~torchrl_srl.objectives.make_srl_terms`.

    Returns: term name -> LossModule, each holding its head.

    >>> import torch
    >>> from tensordict import TensorDict
    >>> from torchrl.data import Bounded
    >>> terms = make_srl_terms_for(
    ...     Bounded(-1.0, 1.0, shape=(2,)), embedding_dim=8, terms=["inverse_dynamics"]
    ... )
    >>> batch = TensorDict(
    ...     {"embedding": torch.randn(4, 8), ("next", "embedding"): torch.randn(4, 8),
    ...      "action": torch.rand(4, 2) * 2 - 1},
    ...     batch_size=[4],
    ... )
    >>> terms["inverse_dynamics"](batch)["loss_inverse_dynamics"].shape  # squared error
    torch.Size([])
    """
    if isinstance(embedding_dim, bool) or not isinstance(embedding_dim, int) or embedding_dim < 1:
        raise ValueError(f"embedding_dim must be a positive int, got {embedding_dim!r}")
    terms = list(terms)
    unknown = [n for n in terms if n not in PAPER_TERMS]
    if unknown:
        raise ValueError(f"unknown SRL terms {unknown}: expected some of {PAPER_TERMS}")
    heads = SRLHeads(
        action_spec,
        embedding_dim=embedding_dim,
        embedding_key=embedding_key,
        action_key=action_key,
        reconstruct=[n.removeprefix(_AUTOENCODING) for n in terms if n.startswith(_AUTOENCODING)],
    )
    return make_srl_terms(
        heads,
        terms,
        probe=probe,
        options=options,
        embedding_keys=(embedding_key, unravel_key(("next", embedding_key))),
    )
