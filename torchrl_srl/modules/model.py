"""``make_srl_model``: the paper's networks around one shared encoder (appendix).

The returned :class:`SRLModel` holds a single :class:`MultimodalEncoder` and every head; the
modules that use the encoder (``transition_encoder``, ``q_network``) hold that same object, so
``SRLModel.parameters()`` and any loss built from it share one set of parameters.

:func:`reading_embedding` gives the losses their Q-network: the same modules, reading the
embedding a loss wrote into the batch. :func:`tensor_q_network` runs either on tensors (the same modules on the same tensors,
the same numbers), for the hot paths that call it once per env step or update: acting, the
double-DQN loss, Q-fix.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from tensordict.utils import NestedKey
from torch import nn
from torchrl.data import Categorical
from torchrl.modules import QValueModule

from torchrl_srl.envs.actions import NUM_ACTIONS
from torchrl_srl.envs.constants import EMBEDDING_KEY, OBSERVATION_KEYS, PIXELS_KEY, TRACK_KEY
from torchrl_srl.modules.embedding import (
    EncoderStage,
    MultimodalEncoder,
    ReuseEmbedding,
    TransitionEncoder,
    validate_modalities,
)
from torchrl_srl.modules.encoders import EMBEDDING_DIM
from torchrl_srl.modules.heads import (
    ACTION_VALUE_KEY,
    RECONSTRUCTION_TARGETS,
    AffineHead,
    action_input,
    add_srl_heads,
)

#: Modalities the paper auto-encodes (§IV: "both o^RGB and o^T as auto-encoding targets").
PAPER_RECONSTRUCTED = (PIXELS_KEY, TRACK_KEY)


class SRLModel(nn.Module):
    """Encoder, transition encoder, Q-network and the SRL heads of one agent.

    Attributes:
        encoder: :class:`MultimodalEncoder`, observations -> ``embedding``.
        transition_encoder: writes ``embedding`` and ``("next", embedding)`` in one call.
        q_head: ``embedding`` -> ``action_value`` (6), affine.
        q_network: ``EncoderStage(encoder) -> q_head -> QValueModule``, the greedy policy: it
            encodes its input's observations. The losses evaluate it as
            :func:`reading_embedding` gives it (reading the embedding a loss wrote).
        decoders: modality -> head ``embedding`` -> ``<modality>_reconstruction``.
        reward_head: [embedding, action, next embedding] -> ``reward_prediction`` (1).
        forward_head: [embedding, action] -> ``next_embedding_prediction`` (30).
        inverse_head: [embedding, next embedding] -> ``action_logits`` (6).
        action_spec: the ``Categorical`` action spec the Q-network acts in.
        action: how that action enters the heads (:func:`~torchrl_srl.modules.action_input`).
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
        dim = encoder.embedding_dim
        self.encoder = encoder
        self.transition_encoder = TransitionEncoder(encoder)
        self.action_spec = Categorical(num_actions)
        self.q_head = TensorDictModule(
            AffineHead([dim], num_actions), in_keys=[emb], out_keys=[ACTION_VALUE_KEY]
        )
        self.q_network = TensorDictSequential(
            EncoderStage(encoder),
            self.q_head,
            QValueModule(spec=self.action_spec, action_value_key=ACTION_VALUE_KEY),
        )
        self.action = action_input(self.action_spec)
        # Registered after the Q head, in the order the paper's model always had them, so that a
        # seed gives the same initial weights.
        add_srl_heads(
            self,
            self.action,
            embedding_dim=dim,
            embedding_key=emb,
            action_key=action_key,
            reconstruct=reconstruct,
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


def reading_embedding(q_network: TensorDictSequential) -> TensorDictSequential:
    """``q_network`` (``SRLModel.q_network``'s layout) with a first stage that reads the
    ``embedding`` its input holds instead of encoding again (:class:`ReuseEmbedding`).

    The Q-network of the losses (DQN, Q-fix): ``SRLLoss`` embeds a batch once and hands it on
    holding ``embedding`` and ``("next", "embedding")``. The same modules, so the same
    parameters (and the same names for them: ``module.0.encoder.*``); acting keeps
    ``q_network``, which always encodes.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> model = make_srl_model(("track", "car"))
    >>> batch = model.encoder(random_transitions(4, ("track", "car")))
    >>> values = reading_embedding(model.q_network)(batch.copy())["action_value"]
    >>> bool((values == model.q_head.module(batch["embedding"])).all())  # of the embedding held
    True
    """
    stage, *rest = q_network.module
    if not isinstance(stage, EncoderStage):
        raise TypeError(
            "reading_embedding takes a Q-network whose first module is an EncoderStage "
            f"(SRLModel.q_network's layout), got {type(stage).__name__}"
        )
    return TensorDictSequential(ReuseEmbedding(stage.encoder), *rest)


@dataclass(frozen=True)
class TensorQNetwork:
    """A Q-network ``EncoderStage -> TensorDictModule head -> QValueModule`` (the layout of
    ``SRLModel.q_network`` and of :func:`reading_embedding`'s) as tensor functions, without the tensordict copies and module
    dispatch of the sequence, which cost more than the vector-only model's own maths.

    :meth:`values` is what the head writes, :meth:`greedy` the action the ``QValueModule``
    takes from those values, :meth:`act` writes every entry the sequence writes, with the
    same values.
    """

    stage: EncoderStage
    head: nn.Module
    action_module: QValueModule

    def values(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The action values of ``tensordict``'s observations (or of the embedding it holds, for
        a :class:`ReuseEmbedding` stage)."""
        return self.head(self.stage.embedding(tensordict))

    def greedy(self, action_value: torch.Tensor) -> torch.Tensor:
        module = self.action_module
        return module.action_func_mapping[module.action_space](action_value)

    def act(self, tensordict: TensorDictBase) -> TensorDictBase:
        """The network's forward: embedding, action values, greedy action, its value."""
        embedding = self.stage.embedding(tensordict)
        action_value = self.head(embedding)
        action = self.greedy(action_value)
        chosen = self.action_module._categorical_action_value(action_value, action)
        action_key, value_key, chosen_key = self.action_module.out_keys
        tensordict.set(self.stage.out_keys[0], embedding)
        tensordict.set(value_key, action_value)
        tensordict.set(action_key, action)
        tensordict.set(chosen_key, chosen)
        return tensordict


def tensor_q_network(
    network: nn.Module,
    action_value_key: NestedKey = ACTION_VALUE_KEY,
    action_key: NestedKey = "action",
) -> TensorQNetwork | None:
    """``network`` as a :class:`TensorQNetwork` when it has ``SRLModel.q_network``'s layout
    (the head reads the embedding and writes ``action_value_key``, the ``QValueModule``
    writes ``action_key`` as indices, without a mask and with an action spec of no feature
    dims), else None: its callers then run the network itself."""
    if not (isinstance(network, TensorDictSequential) and len(network.module) == 3):
        return None
    stage, head, action_module = network.module
    if not (
        isinstance(stage, EncoderStage)
        and type(head) is TensorDictModule
        and type(action_module) is QValueModule
        and action_module.action_space == "categorical"
        and action_module.action_mask_key is None
        and list(head.in_keys) == list(stage.out_keys)
        and list(head.out_keys) == [action_value_key]
        and action_module.action_value_key == action_value_key
        and action_module.out_keys[0] == action_key
        and len(action_module.out_keys) == 3
        and action_module.spec[action_key].shape == ()
    ):
        return None
    return TensorQNetwork(stage, head.module, action_module)
