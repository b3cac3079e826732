"""Spec builders shared by every backend, so that both envs declare exactly the same interface."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, TensorSpec, Unbounded

from torchrl_srl.envs.actions import (
    CONTROL_HIGH,
    CONTROL_LOW,
    NUM_ACTIONS,
    NUM_CONTROLS,
    validate_action_mode,
)
from torchrl_srl.envs.constants import (
    CAR_DIM,
    CAR_KEY,
    CURVATURE_LOOKAHEAD_M,
    IMAGE_CHANNELS,
    IMAGE_SIZE,
    NUM_TRACK_SENSORS,
    OBSERVATION_KEYS,
    PIXELS_KEY,
    STATE_KEY,
    TRACK_KEY,
    TRACK_OFF_VALUE,
    TRACK_SENSOR_RANGE_M,
)

DeviceLike = torch.device | str | None


def make_state_spec(batch_size: Sequence[int], device: DeviceLike = None) -> Composite:
    """Ground truth under ``"state"``: d_c, alpha, speed, distance along track, curvature ahead."""
    bs = torch.Size(batch_size)

    def scalar() -> Unbounded:
        return Unbounded(shape=(*bs, 1), dtype=torch.float32, device=device)

    return Composite(
        track_pos=scalar(),
        angle=scalar(),
        speed_mps=scalar(),
        distance_m=scalar(),
        curvature_ahead=Unbounded(
            shape=(*bs, len(CURVATURE_LOOKAHEAD_M)), dtype=torch.float32, device=device
        ),
        shape=bs,
        device=device,
    )


def make_observation_spec(
    batch_size: Sequence[int],
    *,
    pixels: bool = True,
    track: bool = True,
    car: bool = True,
    state: bool = True,
    extra: Mapping[str, TensorSpec] | None = None,
    device: DeviceLike = None,
) -> Composite:
    """Observation spec: any subset of the three modalities, the ground truth, and extras.

    ``pixels`` uint8 (*B, 3, 64, 64); ``track`` float32 (*B, 19) in metres, -1 off the track;
    ``car`` float32 (*B, 5). ``extra`` entries (e.g. TorcsEnv's SCR fields) are added as given.
    """
    bs = torch.Size(batch_size)
    entries: dict[str, TensorSpec] = {}
    if pixels:
        entries[PIXELS_KEY] = Bounded(
            low=0,
            high=255,
            shape=(*bs, IMAGE_CHANNELS, IMAGE_SIZE, IMAGE_SIZE),
            dtype=torch.uint8,
            device=device,
        )
    if track:
        entries[TRACK_KEY] = Bounded(
            low=TRACK_OFF_VALUE,
            high=TRACK_SENSOR_RANGE_M,
            shape=(*bs, NUM_TRACK_SENSORS),
            dtype=torch.float32,
            device=device,
        )
    if car:
        entries[CAR_KEY] = Unbounded(shape=(*bs, CAR_DIM), dtype=torch.float32, device=device)
    if state:
        entries[STATE_KEY] = make_state_spec(bs, device)
    if extra:
        clash = set(extra) & set(entries)
        if clash:
            raise ValueError(f"extra observation keys {sorted(clash)} clash with built-in keys")
        entries.update(extra)
    if not entries:
        raise ValueError("an observation spec needs at least one of pixels, track, car or state")
    return Composite(entries, shape=bs, device=device)


def make_action_spec(
    batch_size: Sequence[int], device: DeviceLike = None, actions: str = "discrete"
) -> Categorical | Bounded:
    """``actions="discrete"``: ``Categorical(6)``, an int64 index into
    :data:`torchrl_srl.envs.actions.ACTION_TABLE`. ``"continuous"``: ``Bounded`` float32
    ``(*B, 2)`` in [-1, 1], (steering, acceleration/brake)."""
    bs = torch.Size(batch_size)
    if validate_action_mode(actions) == "discrete":
        return Categorical(NUM_ACTIONS, shape=bs, dtype=torch.int64, device=device)
    return Bounded(
        low=CONTROL_LOW,
        high=CONTROL_HIGH,
        shape=(*bs, NUM_CONTROLS),
        dtype=torch.float32,
        device=device,
    )


def make_reward_spec(batch_size: Sequence[int], device: DeviceLike = None) -> Unbounded:
    return Unbounded(shape=(*torch.Size(batch_size), 1), dtype=torch.float32, device=device)


def make_done_spec(batch_size: Sequence[int], device: DeviceLike = None) -> Composite:
    """``done``, ``terminated`` and ``truncated`` (the step limit), bool (*B, 1)."""
    bs = torch.Size(batch_size)

    def flag() -> Categorical:
        return Categorical(2, shape=(*bs, 1), dtype=torch.bool, device=device)

    return Composite(done=flag(), terminated=flag(), truncated=flag(), shape=bs, device=device)


def random_transitions(
    batch_size: int, modalities: Sequence[str] = OBSERVATION_KEYS, seed: int = 0
) -> TensorDict:
    """A replay-like batch of ``batch_size`` random transitions shaped by the specs: the
    ``modalities`` and their ``("next", ...)`` readings, ``action`` indices, ``("next",
    "reward")`` and the done flags, and distinct storage ``index`` values (as a TorchRL replay
    buffer writes on ``sample``). For examples and tests; seeds torch's global generator too.

    >>> batch = random_transitions(4, ("track", "car"))
    >>> sorted(batch.keys()), batch["next", "track"].shape
    (['action', 'car', 'index', 'next', 'track'], torch.Size([4, 19]))
    """
    generator = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)  # spec.rand() draws from the global generator
    flags = {m: m in modalities for m in OBSERVATION_KEYS}
    spec = make_observation_spec((batch_size,), state=False, **flags)
    td = spec.rand()
    td["next"] = spec.rand()
    td["action"] = torch.randint(0, NUM_ACTIONS, (batch_size,), generator=generator)
    td["next", "reward"] = torch.randn(batch_size, 1, generator=generator)
    td["next", "done"] = torch.zeros(batch_size, 1, dtype=torch.bool)
    td["next", "terminated"] = torch.rand(batch_size, 1, generator=generator) < 0.2
    td["index"] = torch.randperm(1000, generator=generator)[:batch_size]
    return td
