"""``make_sac_model``: a soft actor-critic (SAC) agent on the paper's shared encoder, for the
continuous actions (steering, acceleration/brake in [-1, 1]) both backends offer.

The paper learns with DQN over six actions and names continuous control as future work; this
is that agent in the same mould. One :class:`MultimodalEncoder` writes the 30-d ``embedding``;
the actor, the critics and every SRL head read it. The critics' TD loss shapes the encoder
(together with the SRL terms); the actor's loss does not
(:class:`~torchrl_srl.objectives.sac.EmbeddingSACLoss`).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictSequential
from tensordict.utils import NestedKey
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.modules.embedding import MultimodalEncoder, TransitionEncoder
from torchrl_srl.modules.heads import action_input, add_srl_heads

#: Where the actor writes its Gaussian's parameters (before the tanh) and the critic its value.
LOC_KEY, SCALE_KEY = "loc", "scale"
STATE_ACTION_VALUE_KEY = "state_action_value"


class _Critic(nn.Module):
    """Q(s, a): an MLP on the concatenation [embedding; action]."""

    def __init__(self, embedding_dim: int, action_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.mlp = MLP(
            in_features=embedding_dim + action_dim,
            out_features=1,
            num_cells=list(hidden),
            activation_class=nn.ReLU,
        )

    def forward(self, embedding: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(torch.cat([embedding, action], -1))


class SACModel(nn.Module):
    """Encoder, transition encoder, actor, critic and SRL heads of one SAC agent.

    Attributes:
        encoder: :class:`MultimodalEncoder`, observations -> ``embedding``.
        transition_encoder: writes ``embedding`` and ``("next", embedding)`` in one call.
        actor: ``embedding`` -> TanhNormal over the action in [-1, 1]; the actor of
            TorchRL's ``SACLoss``, which reads the embeddings ``SRLLoss`` wrote.
        qvalue: [``embedding``, ``action``] -> ``state_action_value``: the critics' structure.
            SACLoss trains ``num_qvalue_nets`` fresh copies of its parameters (and their
            targets), held in the loss, not here; acting and evaluation need the actor only.
        policy: ``encoder -> actor``, sampling: the exploration policy for collection.
        greedy_policy: ``encoder -> tanh(loc)``, the actor's deterministic action: evaluation.
        decoders, reward_head, forward_head, inverse_head, action: the SRL heads for the
            continuous action (:func:`~torchrl_srl.modules.make_srl_heads`).
        action_spec: the ``Bounded`` action spec the agent acts in.
    """

    def __init__(
        self,
        encoder: MultimodalEncoder,
        action_spec: Bounded,
        *,
        hidden: Sequence[int],
        reconstruct: Sequence[str],
        action_key: NestedKey,
    ) -> None:
        super().__init__()
        self.action = action_input(action_spec)
        if self.action.kind != "continuous" or action_spec.ndim != 1:
            raise ValueError(
                f"SAC acts in a continuous (Bounded) action spec of shape (n,), got {action_spec}"
            )
        emb = encoder.out_keys[0]
        dim = encoder.embedding_dim
        n = self.action.size
        self.action_spec = action_spec
        self.encoder = encoder
        self.transition_encoder = TransitionEncoder(encoder)
        actor_net = nn.Sequential(
            MLP(in_features=dim, out_features=2 * n, num_cells=list(hidden)),
            NormalParamExtractor(),
        )
        actor_params = TensorDictModule(actor_net, in_keys=[emb], out_keys=[LOC_KEY, SCALE_KEY])
        low, high = action_spec.space.low, action_spec.space.high
        self.actor = ProbabilisticActor(
            actor_params,
            in_keys=[LOC_KEY, SCALE_KEY],
            out_keys=[action_key],
            spec=action_spec,
            distribution_class=TanhNormal,
            distribution_kwargs={"low": low, "high": high},
        )
        self.qvalue = TensorDictModule(
            _Critic(dim, n, hidden), in_keys=[emb, action_key], out_keys=[STATE_ACTION_VALUE_KEY]
        )
        self.policy = TensorDictSequential(encoder, self.actor)
        # TanhNormal's deterministic sample, tanh(loc) mapped onto [low, high], with no sampling.
        self.greedy_policy = TensorDictSequential(
            encoder,
            actor_params,
            TensorDictModule(_Squash(low, high), in_keys=[LOC_KEY], out_keys=[action_key]),
        )
        add_srl_heads(
            self,
            self.action,
            embedding_dim=dim,
            embedding_key=emb,
            action_key=action_key,
            reconstruct=reconstruct,
        )


class _Squash(nn.Module):
    """loc -> the action TanhNormal(loc, .) on [low, high] gives deterministically."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("half_range", (high - low) / 2)
        self.register_buffer("centre", (high + low) / 2)

    def forward(self, loc: torch.Tensor) -> torch.Tensor:
        return torch.tanh(loc) * self.half_range + self.centre


def make_sac_model(
    modalities: Sequence[str],
    action_spec: Bounded,
    *,
    embedding_dim: int,
    hidden: Sequence[int] = (64,),
    reconstruct: Sequence[str] = (),
    embedding_key: NestedKey = EMBEDDING_KEY,
    action_key: NestedKey = "action",
) -> SACModel:
    """A SAC agent on the paper's encoder for ``modalities`` and a continuous ``action_spec``
    (e.g. ``ProceduralRacingEnv(actions="continuous").action_spec``; its batch dims are
    dropped). ``hidden``: the actor's and the critic's hidden layer sizes."""
    spec = action_spec[(0,) * (action_spec.ndim - 1)] if action_spec.ndim > 1 else action_spec
    encoder = MultimodalEncoder(modalities, embedding_dim=embedding_dim, out_key=embedding_key)
    return SACModel(
        encoder, spec, hidden=hidden, reconstruct=tuple(reconstruct), action_key=action_key
    )
