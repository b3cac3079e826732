"""Encoders, shared embedding and affine heads (paper appendix, "Network architectures").

Start with :func:`make_srl_model`: it builds one :class:`MultimodalEncoder` (any subset of
pixels/track/car, averaged into a 30-d ``embedding``), the :class:`TransitionEncoder` that embeds a
batch's observations and next observations in one call, the Q-network for ``DQNLoss`` and every
SRL head. :func:`make_srl_heads` builds the SRL heads for any embedding size and action spec,
and :func:`make_sac_model` a soft actor-critic on the same encoder for continuous actions.
"""

from torchrl_srl.modules.actor_critic import SACModel, make_sac_model
from torchrl_srl.modules.embedding import (
    FEATURE_SHAPES,
    EncoderStage,
    MultimodalEncoder,
    ReuseEmbedding,
    TransitionEncoder,
)
from torchrl_srl.modules.encoders import EMBEDDING_DIM, CarEncoder, PixelEncoder, TrackEncoder
from torchrl_srl.modules.heads import (
    ACTION_LOGITS_KEY,
    ACTION_VALUE_KEY,
    NEXT_EMBEDDING_PREDICTION_KEY,
    RECONSTRUCTION_KEYS,
    RECONSTRUCTION_TARGETS,
    REWARD_PREDICTION_KEY,
    ActionInput,
    AffineHead,
    action_input,
    downsample_pixels,
    make_srl_heads,
)
from torchrl_srl.modules.model import SRLModel, make_srl_model, reading_embedding

__all__ = [
    "ACTION_LOGITS_KEY",
    "ACTION_VALUE_KEY",
    "EMBEDDING_DIM",
    "FEATURE_SHAPES",
    "NEXT_EMBEDDING_PREDICTION_KEY",
    "RECONSTRUCTION_KEYS",
    "RECONSTRUCTION_TARGETS",
    "REWARD_PREDICTION_KEY",
    "ActionInput",
    "AffineHead",
    "CarEncoder",
    "EncoderStage",
    "MultimodalEncoder",
    "PixelEncoder",
    "ReuseEmbedding",
    "SACModel",
    "SRLModel",
    "TrackEncoder",
    "TransitionEncoder",
    "action_input",
    "downsample_pixels",
    "make_sac_model",
    "make_srl_heads",
    "make_srl_model",
    "reading_embedding",
]
