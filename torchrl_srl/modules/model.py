"""``make_srl_model``: the paper's networks around one shared encoder (appendix).

The returned :class:`SRLModel` holds a single :class:`MultimodalEncoder` and every head; the
modules that use the encoder (``transition_encoder``, ``q_network``) hold that same object, so
``SRLModel.parameters()`` and any loss built from it share one set of parameters.
"""

from __future__ import annotations

from collections.abc import Sequence

from tensordict.nn import TensorDictModule, TensorDictSequential
from tensordict.utils import NestedKey, unravel_key
from torch import nn
from torchrl.data import Categorical
from torchrl.modules import QValueModule

from torchrl_srl.envs.actions import NUM_ACTIONS
from torchrl_srl.envs.constants import (
    EMBEDDING_KEY,
    IMAGE_CHANNELS,
    NUM_TRACK_SENSORS,
    OBSERVATION_KEYS,
    PIXELS_KEY,
    RECON_IMAGE_SIZE,
    TRACK_KEY,
)
from torchrl_srl.modules.embedding import (
    MultimodalEncoder,
    ReuseEmbedding,
    TransitionEncoder,
    validate_modalities,
)
from torchrl_srl.modules.encoders import EMBEDDING_DIM
from torchrl_srl.modules.heads import (
    ACTION_LOGITS_KEY,
    ACTION_VALUE_KEY,
    NEXT_EMBEDDING_PREDICTION_KEY,
    RECONSTRUCTION_KEYS,
    RECONSTRUCTION_TARGETS,
    REWARD_PREDICTION_KEY,
    AffineHead,
)

#: Modalities the paper auto-encodes (§IV: "both o^RGB and o^T as auto-encoding targets").
PAPER_RECONSTRUCTED = (PIXELS_KEY, TRACK_KEY)
_RECON_SHAPES = {
    PIXELS_KEY: (IMAGE_CHANNELS, RECON_IMAGE_SIZE, RECON_IMAGE_SIZE),
    TRACK_KEY: (NUM_TRACK_SENSORS,),
}


class SRLModel(nn.Module):
    """Encoder, transition encoder, Q-network and the SRL heads of one agent.

    Attributes:
        encoder: :class:`MultimodalEncoder`, observations -> ``embedding``.
        transition_encoder: writes ``embedding`` and ``("next", embedding)`` in one call.
        q_head: ``embedding`` -> ``action_value`` (6), affine.
        q_network: ``ReuseEmbedding(encoder) -> q_head -> QValueModule``; the greedy policy and
            the value network for ``DQNLoss``.
        decoders: modality -> head ``embedding`` -> ``<modality>_reconstruction``.
        reward_head: [embedding, action, next embedding] -> ``reward_prediction`` (1).
        forward_head: [embedding, action] -> ``next_embedding_prediction`` (30).
        inverse_head: [embedding, next embedding] -> ``action_logits`` (6).
        action_spec: the ``Categorical`` action spec the Q-network acts in.
    """

    def __init__(
        self,
        encoder: MultimodalEncoder,
        *,
        num_actions: int,
        reconstruct: Sequence[str],
        action_key: NestedKey,
    ) -> None:
        super().__init__()
        emb = encoder.out_keys[0]
        next_emb = unravel_key(("next", emb))
        dim = encoder.embedding_dim
        self.encoder = encoder
        self.transition_encoder = TransitionEncoder(encoder)
        self.action_spec = Categorical(num_actions)
        self.q_head = TensorDictModule(
            AffineHead([dim], num_actions), in_keys=[emb], out_keys=[ACTION_VALUE_KEY]
        )
        self.q_network = TensorDictSequential(
            ReuseEmbedding(encoder),
            self.q_head,
            QValueModule(spec=self.action_spec, action_value_key=ACTION_VALUE_KEY),
        )
        self.decoders = nn.ModuleDict(
            {
                m: TensorDictModule(
                    AffineHead([dim], _RECON_SHAPES[m]),
                    in_keys=[emb],
                    out_keys=[RECONSTRUCTION_KEYS[m]],
                )
                for m in reconstruct
            }
        )
        self.reward_head = TensorDictModule(
            AffineHead([dim, num_actions, dim], 1, one_hot_inputs=[1]),
            in_keys=[emb, action_key, next_emb],
            out_keys=[REWARD_PREDICTION_KEY],
        )
        self.forward_head = TensorDictModule(
            AffineHead([dim, num_actions], dim, one_hot_inputs=[1]),
            in_keys=[emb, action_key],
            out_keys=[NEXT_EMBEDDING_PREDICTION_KEY],
        )
        self.inverse_head = TensorDictModule(
            AffineHead([dim, dim], num_actions),
            in_keys=[emb, next_emb],
            out_keys=[ACTION_LOGITS_KEY],
        )


def make_srl_model(
    modalities: Sequence[str] = OBSERVATION_KEYS,
    *,
    embedding_dim: int = EMBEDDING_DIM,
    num_actions: int = NUM_ACTIONS,
    reconstruct: Sequence[str] | None = None,
    embedding_key: NestedKey = EMBEDDING_KEY,
    action_key: NestedKey = "action",
) -> SRLModel:
    """Build the paper's networks for any non-empty subset of ``("pixels", "track", "car")``.

    ``reconstruct`` lists the auto-encoded modalities; by default the paper's (pixels, track)
    among those present. Each must be one of the present modalities that has a decoder target.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> model = make_srl_model(("track", "car"))
    >>> sorted(model.decoders)  # only the range finders are auto-encoded without pixels
    ['track']
    >>> model.q_network(random_transitions(4, ("track", "car")))["action"].shape  # greedy
    torch.Size([4])
    """
    modalities = validate_modalities(modalities)
    if reconstruct is None:
        reconstruct = tuple(m for m in PAPER_RECONSTRUCTED if m in modalities)
    bad = [m for m in reconstruct if m not in modalities or m not in RECONSTRUCTION_TARGETS]
    if bad:
        raise ValueError(
            f"cannot reconstruct {bad}: expected present modalities among "
            f"{tuple(RECONSTRUCTION_TARGETS)} (model modalities {modalities})"
        )
    if num_actions < 2:
        raise ValueError(f"num_actions must be >= 2, got {num_actions}")
    encoder = MultimodalEncoder(modalities, embedding_dim=embedding_dim, out_key=embedding_key)
    return SRLModel(
        encoder, num_actions=num_actions, reconstruct=tuple(reconstruct), action_key=action_key
    )
