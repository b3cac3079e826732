"""The shared state embedding s(o) and the modules that write it into tensordicts.

- :class:`MultimodalEncoder` reads any non-empty subset of ``pixels``, ``track``, ``car`` and writes
  ``"embedding"``: the mean of the per-modality encodings (appendix: "averaging over the different
  modalities"). It is the encoder of the acting policy.
- :class:`TransitionEncoder` writes ``"embedding"`` and ``("next", "embedding")`` for a batch of
  transitions in **one** encoder call (root and next observations concatenated along the batch),
  so that every SRL loss reads both and none re-runs the encoder. It takes any TensorDict
  encoder, ours or a user's.
- :class:`EncoderStage` is the encoder stage of the acting Q-network (``SRLModel.q_network``): it
  always encodes the observations it is given, whatever embedding the tensordict already holds
  (one that travels between env steps carries the previous step's along: ``step_mdp`` keeps
  root keys).
- :class:`ReuseEmbedding` is the encoder stage of the losses' Q-network
  (:func:`~torchrl_srl.modules.model.reading_embedding`): a tensordict that holds ``embedding``
  (written by the loss's one :class:`TransitionEncoder` call) is read, not encoded again; one
  without it is encoded. Double DQN evaluates its value network three times: online on s_t
  (read: the RL gradient reaches the encoder through the shared embedding), online on s_t+1
  without gradient (the action choice: the next embedding is read, under ``no_grad`` in
  :class:`~torchrl_srl.objectives.DoubleDQNLoss`, detached with TorchRL's ``DQNLoss``, which
  swaps in detached parameters) and with the target parameters on s_t+1 (encoded with the
  target encoder: a stage computing with other parameters than the encoder's own never reads
  an embedding). So the TD target uses the target encoder and never carries gradient through
  ``("next", "embedding")`` (the pitfall of feeding a grad-carrying next embedding to DQN's
  value estimator).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey, unravel_key
from torch import nn

from torchrl_srl.envs.constants import (
    CAR_DIM,
    CAR_KEY,
    EMBEDDING_KEY,
    IMAGE_CHANNELS,
    IMAGE_SIZE,
    NUM_TRACK_SENSORS,
    OBSERVATION_KEYS,
    PIXELS_KEY,
    TRACK_KEY,
)
from torchrl_srl.modules.encoders import EMBEDDING_DIM, CarEncoder, PixelEncoder, TrackEncoder

_ENCODERS: dict[str, type[nn.Module]] = {
    PIXELS_KEY: PixelEncoder,
    TRACK_KEY: TrackEncoder,
    CAR_KEY: CarEncoder,
}
#: Trailing (feature) shape each modality's encoder expects.
FEATURE_SHAPES: dict[str, tuple[int, ...]] = {
    PIXELS_KEY: (IMAGE_CHANNELS, IMAGE_SIZE, IMAGE_SIZE),
    TRACK_KEY: (NUM_TRACK_SENSORS,),
    CAR_KEY: (CAR_DIM,),
}


def validate_modalities(modalities: Sequence[str]) -> tuple[str, ...]:
    """Return ``modalities`` as a tuple in the canonical order, or raise naming the bad value."""
    if isinstance(modalities, str):
        modalities = (modalities,)
    modalities = tuple(modalities)
    unknown = [m for m in modalities if m not in _ENCODERS]
    if unknown:
        raise ValueError(f"unknown modalities {unknown}: expected a subset of {OBSERVATION_KEYS}")
    if len(set(modalities)) != len(modalities):
        raise ValueError(f"modalities {modalities} list a modality twice")
    if not modalities:
        raise ValueError(f"at least one modality is needed, a subset of {OBSERVATION_KEYS}")
    return tuple(m for m in OBSERVATION_KEYS if m in modalities)


class MultimodalEncoder(TensorDictModuleBase):
    """s(o) = mean over the present modalities m of encoder_m(o^m), written under ``out_key``.

    Args:
        modalities: any non-empty subset of ``("pixels", "track", "car")``.
        embedding_dim: size of the shared embedding (30 in the paper).
        obs_keys: optional mapping modality -> tensordict key (defaults to the modality name).
        out_key: where the embedding is written.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> encoder = MultimodalEncoder(("track", "car"))
    >>> encoder(random_transitions(4, ("track", "car")))["embedding"].shape
    torch.Size([4, 30])
    """

    def __init__(
        self,
        modalities: Sequence[str] = OBSERVATION_KEYS,
        *,
        embedding_dim: int = EMBEDDING_DIM,
        obs_keys: Mapping[str, NestedKey] | None = None,
        out_key: NestedKey = EMBEDDING_KEY,
    ) -> None:
        super().__init__()
        self.modalities = validate_modalities(modalities)
        obs_keys = dict(obs_keys or {})
        stray = set(obs_keys) - set(self.modalities)
        if stray:
            raise ValueError(f"obs_keys names modalities {sorted(stray)} not in {self.modalities}")
        self.embedding_dim = embedding_dim
        # Registered as direct children (not in a ModuleDict): a flatter module tree makes
        # TorchRL's parameter swapping cheaper.
        for m in self.modalities:
            self.add_module(m, _ENCODERS[m](embedding_dim))
        self.in_keys = [obs_keys.get(m, m) for m in self.modalities]
        self.out_keys = [out_key]
        # (modality, key, feature shape) per modality, looked up once: embed() runs per env
        # step and several times per update.
        self._plan = tuple(
            (m, key, FEATURE_SHAPES[m])
            for m, key in zip(self.modalities, self.in_keys, strict=True)
        )

    @property
    def encoders(self) -> dict[str, nn.Module]:
        """modality -> its encoder."""
        return {m: getattr(self, m) for m in self.modalities}

    def embed(self, observations: Sequence[torch.Tensor]) -> torch.Tensor:
        """Embed one tensor per modality (in ``self.modalities`` order); checks shapes and dtypes."""
        total = None
        for (modality, key, shape), obs in zip(self._plan, observations, strict=True):
            if obs.shape[-len(shape) :] != shape:
                raise ValueError(
                    f"{key!r} must have trailing shape {shape} ({modality}), got {tuple(obs.shape)}"
                )
            if modality == PIXELS_KEY and obs.dtype != torch.uint8:
                raise ValueError(
                    f"{key!r} must be uint8 in [0, 255] (the encoder scales it), got {obs.dtype}"
                )
            # The registered encoder (one set later by assignment too), without __getattr__.
            encoded = self._modules[modality](obs)
            total = encoded if total is None else total + encoded
        return total / len(self._plan)

    def read(self, tensordict: TensorDictBase, prefix: tuple[str, ...] = ()) -> list[torch.Tensor]:
        """The observation tensors under ``prefix`` (e.g. ``("next",)``), with a clear KeyError."""
        out = []
        for key in self.in_keys:
            full = (*prefix, *((key,) if isinstance(key, str) else key))
            value = tensordict.get(full, default=None)
            if value is None:
                raise KeyError(
                    f"{type(self).__name__} needs {full!r} (modalities {self.modalities}); "
                    f"the tensordict has {sorted(map(str, tensordict.keys(True, True)))}"
                )
            out.append(value)
        return out

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_keys[0], self.embed(self.read(tensordict)))
        return tensordict


class TransitionEncoder(TensorDictModuleBase):
    """Writes ``out_key`` and ``("next", out_key)`` with one batched call of ``encoder``.

    ``encoder`` is any ``TensorDictModuleBase`` that reads observation keys (its ``in_keys``) and
    writes one embedding key: a :class:`MultimodalEncoder`, or a user's own ``TensorDictModule``
    / ``TensorDictSequential`` (then name the embedding with ``embedding_key`` when it writes
    several keys). Root and next observations are concatenated along the first batch
    dimension, embedded once, and split again. Gradients flow into the encoder from both
    halves; losses that must not send gradient through the next embedding detach it themselves.

    >>> import torch
    >>> from tensordict import TensorDict
    >>> from tensordict.nn import TensorDictModule
    >>> yours = TensorDictModule(torch.nn.Linear(4, 16), ["observation"], ["z"])
    >>> batch = TensorDict(
    ...     {"observation": torch.randn(8, 4), ("next", "observation"): torch.randn(8, 4)}, [8]
    ... )
    >>> batch = TransitionEncoder(yours)(batch)
    >>> batch["z"].shape, batch["next", "z"].shape
    (torch.Size([8, 16]), torch.Size([8, 16]))
    """

    def __init__(
        self, encoder: TensorDictModuleBase, *, embedding_key: NestedKey | None = None
    ) -> None:
        super().__init__()
        if not isinstance(encoder, TensorDictModuleBase):
            raise TypeError(
                "TransitionEncoder needs a TensorDictModule encoder (observation keys in, one "
                f"embedding key out), got {type(encoder).__name__}"
            )
        if embedding_key is None:
            if len(encoder.out_keys) != 1:
                raise ValueError(
                    f"the encoder writes {list(encoder.out_keys)}: pass embedding_key= to say "
                    "which one is the embedding"
                )
            embedding_key = encoder.out_keys[0]
        elif embedding_key not in encoder.out_keys:
            raise ValueError(
                f"embedding_key {embedding_key!r} is not written by the encoder (it writes "
                f"{list(encoder.out_keys)})"
            )
        self.encoder = encoder
        self.in_keys = [*encoder.in_keys, *[unravel_key(("next", k)) for k in encoder.in_keys]]
        self.out_keys = [embedding_key, unravel_key(("next", embedding_key))]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if isinstance(self.encoder, MultimodalEncoder):  # no tensordict for the batched call
            root = self.encoder.read(tensordict)
            following = self.encoder.read(tensordict, ("next",))
            n = root[0].shape[0]
            both = self.encoder.embed(
                [torch.cat(pair) for pair in zip(root, following, strict=True)]
            )
        else:
            n = tensordict.batch_size[0]
            observations = {
                key: torch.cat(
                    [
                        self._read(tensordict, key),
                        self._read(tensordict, unravel_key(("next", key))),
                    ]
                )
                for key in self.encoder.in_keys
            }
            batch = TensorDict(
                observations,
                batch_size=[2 * n, *tensordict.batch_size[1:]],
                device=tensordict.device,
            )
            both = self.encoder(batch).get(self.out_keys[0])
        tensordict.set(self.out_keys[0], both[:n])
        tensordict.set(self.out_keys[1], both[n:])
        return tensordict

    def _read(self, tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = tensordict.get(key, default=None)
        if value is None:
            raise KeyError(
                f"TransitionEncoder needs {key!r} (the encoder reads {list(self.encoder.in_keys)}, "
                f"at the root and under 'next'); the tensordict has "
                f"{sorted(map(str, tensordict.keys(True, True)))}"
            )
        return value


class EncoderStage(TensorDictModuleBase):
    """``encoder`` as the first stage of a Q-network: writes the embedding of the observations
    it is given, whatever embedding the tensordict already holds.

    The acting Q-network's (``SRLModel.q_network``): a tensordict that travels between env
    steps carries the previous step's ``embedding`` along (``step_mdp`` keeps root keys), and
    reading that would make a policy act on a stale observation. It wraps the encoder rather
    than being it, so that the Q-network's parameters keep their names
    (``q_network.module.0.encoder.*``) and :class:`ReuseEmbedding` can stand in its place.
    """

    def __init__(self, encoder: MultimodalEncoder) -> None:
        super().__init__()
        self.encoder = encoder
        self.in_keys = list(encoder.in_keys)
        self.out_keys = list(encoder.out_keys)

    def embedding(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The embedding :meth:`forward` writes, returned instead of written (for callers that
        go on with tensors, e.g. :class:`~torchrl_srl.objectives.DoubleDQNLoss`)."""
        # The encoder's own forward, without a second module call.
        return self.encoder.embed(self.encoder.read(tensordict))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_keys[0], self.embedding(tensordict))
        return tensordict


class ReuseEmbedding(EncoderStage):
    """Encoder stage that reads the ``out_key`` its input holds instead of encoding again.

    The losses' Q-network's (:func:`~torchrl_srl.modules.model.reading_embedding`): a loss
    that has just written ``embedding`` from a tensordict's own observations (``SRLLoss``'s one
    :class:`TransitionEncoder` call) hands that tensordict on, and the Q-network reads it; a
    tensordict without it (``rl``'s batches, Q-fix's snapshot) is encoded. Which parameter set
    the encoder holds decides how (``TensorDictParams.to_module`` swaps sets in):

    - its own registered ``nn.Parameter`` objects ("live"): the embedding is read as is, so a
      gradient reaches the encoder through it (none under ``torch.no_grad()``);
    - a detached view of exactly those tensors (DQNLoss's double-DQN action choice, the
      ``.data`` copies other TorchRL losses use to block gradients): read **detached**, which
      equals encoding with detached parameters in value and in gradient (none). Not checked
      under ``torch.compile`` (encodes instead);
    - anything else (target networks, clones): encoded from the observations, so a target
      network never reads an embedding made by the online encoder.

    >>> import torch
    >>> from torchrl_srl.envs.specs import random_transitions
    >>> encoder = MultimodalEncoder(("track", "car"))
    >>> batch = encoder(random_transitions(4, ("track", "car")))
    >>> written = batch["embedding"]
    >>> ReuseEmbedding(encoder)(batch.copy())["embedding"] is written  # read
    True
    >>> EncoderStage(encoder)(batch.copy())["embedding"] is written  # encoded again
    False
    """

    def __init__(self, encoder: MultimodalEncoder) -> None:
        super().__init__(encoder)
        # (owner module, attribute, live parameter) per parameter; a tuple, so nothing is
        # registered twice. Swaps replace the attributes of these same owner modules.
        self._slots = tuple(
            (module, name, parameter)
            for module in encoder.modules()
            for name, parameter in module.named_parameters(recurse=False)
        )

    def _parameter_set(self) -> str:
        # The first slot settles the usual cases (a target copy: "other") in one read.
        module, name, live = self._slots[0]
        first = _attribute(module, name)
        if first is not live and (torch.compiler.is_compiling() or not _same_memory(first, live)):
            return "other"
        current = [_attribute(module, name) for module, name, _ in self._slots]
        if all(c is live for c, (_, _, live) in zip(current, self._slots, strict=True)):
            return "live"
        if not torch.compiler.is_compiling() and all(
            _same_memory(c, live) for c, (_, _, live) in zip(current, self._slots, strict=True)
        ):
            return "detached"
        return "other"

    def embedding(self, tensordict: TensorDictBase) -> torch.Tensor:
        embedding = tensordict.get(self.out_keys[0], None)
        if embedding is not None:
            parameter_set = self._parameter_set()
            if parameter_set == "live":
                return embedding
            if parameter_set == "detached":
                return embedding.detach()
        return super().embedding(tensordict)


def _attribute(module: nn.Module, name: str) -> torch.Tensor:
    """``getattr(module, name)`` for a parameter slot, reading the dicts (skips __getattr__)."""
    value = module._parameters.get(name)
    if value is None:
        value = module._buffers.get(name)
        if value is None:
            value = module.__dict__.get(name)
    return value


def _same_memory(a: torch.Tensor, b: torch.Tensor) -> bool:
    return a.data_ptr() == b.data_ptr() and a.shape == b.shape and a.stride() == b.stride()
