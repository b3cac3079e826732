"""The bridge's wire format, Python side (the C++ side is ``bridge/protocol.h``; a test checks
that both state the same numbers).

One UDP datagram per message over 127.0.0.1, little-endian. Every message starts with
``magic, version, kind, episode, step``. Each race the bridge first sends HELLO with the random
token TORCS was launched with (``SRL_BRIDGE_TOKEN``): the client then accepts datagrams from that
address only, so no other local process can pose as the bridge. The bridge sends OBS(episode, step) and blocks until the
reply for exactly (episode, step) arrives; the client discards every OBS that is not the one it
waits for. An OBS carries flags, the counts of range finders and curvature lookaheads, the length
of the camera image (0 without one), then float32 values: the core block (SI units, the shared env
keys' conventions), the range finders, the curvature lookahead and the SCR block (SCR names, units
and signs), then the image (side x side RGB bytes, top row first).

A fixed binary layout, so parsing is a few ``struct`` calls (no text, no tensors): the client
receives each datagram into a fresh buffer of ``ObsLayout.receive_bytes`` and makes its tensors as
views of that buffer (see ``TorcsEnv``).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

MAGIC_OBS = 0x4F4C5253  # "SRLO"
MAGIC_CMD = 0x434C5253  # "SRLC"
VERSION = 2

KIND_OBS = 1
KIND_BYE = 2
KIND_ACT = 3
KIND_END = 4
KIND_HELLO = 5

HEADER = struct.Struct("<IHHII")
OBS_META = struct.Struct("<IHHI")
ACT = struct.Struct("<IHHIIfff")
END = struct.Struct("<IHHIII")
#: Bytes of the per-launch token a HELLO carries.
TOKEN_BYTES = 16
HELLO = struct.Struct(f"<IHHII{TOKEN_BYTES}s")
HEADER_BYTES = HEADER.size
OBS_PAYLOAD_OFFSET = HEADER.size + OBS_META.size

FLAG_FIRST = 1
FLAG_LAP_COMPLETE = 2
FLAG_CAR_OUT = 4

# Core block (indices into the float payload).
F_SPEED_X = 0
F_WHEEL_SPIN = 1  # 4 values
F_TRACK_POS = 5
F_ANGLE = 6
F_SPEED_MPS = 7
F_DISTANCE_M = 8
F_ELAPSED_S = 9
CORE_FLOATS = 10

#: The SCR block, in wire order: (name, width). SCR's units and signs: angle is track axis minus
#: car heading (rad), speeds km/h, rpm is engine rad/s x 10, distances m, lap times s.
SCR_FIELDS: tuple[tuple[str, int], ...] = (
    ("angle", 1),
    ("curLapTime", 1),
    ("damage", 1),
    ("distFromStart", 1),
    ("distRaced", 1),
    ("fuel", 1),
    ("gear", 1),
    ("lastLapTime", 1),
    ("racePos", 1),
    ("rpm", 1),
    ("speedX", 1),
    ("speedY", 1),
    ("speedZ", 1),
    ("trackPos", 1),
    ("wheelSpinVel", 4),
    ("z", 1),
)
SCR_FLOATS = sum(width for _, width in SCR_FIELDS)


def _scr_slices() -> dict[str, slice]:
    out, start = {}, 0
    for name, width in SCR_FIELDS:
        out[name] = slice(start, start + width)
        start += width
    return out


#: Where each SCR field sits within the SCR block (and in TorcsEnv's packed ``"scr"`` tensor).
SCR_SLICES: dict[str, slice] = _scr_slices()
FIXED_FLOATS = CORE_FLOATS + SCR_FLOATS
MAX_TRACK = 64
MAX_LOOKAHEAD = 16
MAX_PIXELS = 128
#: Bytes at the end of the client's receive buffer (after the datagram, one spare byte and
#: padding to 4) that the client fills in itself: TorcsEnv writes its step's reward (float32) and
#: done flags (bool bytes) there, so that one allocation holds every tensor of a step.
CLIENT_SLOT_BYTES = 8


class ProtocolError(ValueError):
    """A datagram that is not a well-formed bridge message (the reason says what is wrong)."""


@dataclass(frozen=True)
class ObsLayout:
    """Where each block sits in an OBS payload for ``n_track`` range finders, ``n_lookahead``
    curvature distances and a camera image of ``pixels`` x ``pixels`` RGB (0: none); ``size`` is
    the datagram length without the image, ``image_bytes`` the image's."""

    n_track: int
    n_lookahead: int
    pixels: int = 0

    def __post_init__(self) -> None:
        if not 0 <= self.pixels <= MAX_PIXELS:
            raise ValueError(f"pixels must be in [0, {MAX_PIXELS}], got {self.pixels}")
        if not 1 <= self.n_track <= MAX_TRACK:
            raise ValueError(f"n_track must be in [1, {MAX_TRACK}], got {self.n_track}")
        if not 0 <= self.n_lookahead <= MAX_LOOKAHEAD:
            raise ValueError(f"n_lookahead must be in [0, {MAX_LOOKAHEAD}], got {self.n_lookahead}")

    @property
    def n_floats(self) -> int:
        return FIXED_FLOATS + self.n_track + self.n_lookahead

    @property
    def size(self) -> int:
        return OBS_PAYLOAD_OFFSET + 4 * self.n_floats

    @property
    def image_bytes(self) -> int:
        return 3 * self.pixels * self.pixels

    @property
    def image(self) -> slice:
        """Where the camera image sits in an OBS datagram (bytes)."""
        return slice(self.size, self.size + self.image_bytes)

    @property
    def client_slot_offset(self) -> int:
        """Byte offset of the CLIENT_SLOT_BYTES in a receive buffer: after the longest valid
        datagram plus one spare byte (an oversized datagram reaches the parser whole), rounded
        up to a float32 boundary."""
        return (self.size + self.image_bytes + 1 + 3) // 4 * 4

    @property
    def receive_bytes(self) -> int:
        """Size of the client's receive buffer for one datagram (a multiple of 4)."""
        return self.client_slot_offset + CLIENT_SLOT_BYTES

    @cached_property
    def floats(self) -> struct.Struct:
        """The float32 payload of an OBS, unpacked from offset OBS_PAYLOAD_OFFSET."""
        return struct.Struct(f"<{self.n_floats}f")

    @property
    def track(self) -> slice:
        return slice(CORE_FLOATS, CORE_FLOATS + self.n_track)

    @property
    def lookahead(self) -> slice:
        start = CORE_FLOATS + self.n_track
        return slice(start, start + self.n_lookahead)

    @property
    def scr_block(self) -> slice:
        start = CORE_FLOATS + self.n_track + self.n_lookahead
        return slice(start, start + SCR_FLOATS)

    @property
    def scr(self) -> dict[str, slice]:
        """Each SCR field's slice of the payload."""
        offset = self.scr_block.start
        return {name: slice(offset + s.start, offset + s.stop) for name, s in SCR_SLICES.items()}


class Observation(NamedTuple):
    """A parsed OBS: ``values`` holds its ``layout.n_floats`` float32 values as Python floats and
    ``data`` is the buffer it was parsed from (the client's tensors are views of it; it is never
    reused). A NamedTuple: one is made per step, and a frozen dataclass costs several times more
    to build."""

    episode: int
    step: int
    flags: int
    values: tuple[float, ...]
    data: bytearray


class Bye(NamedTuple):
    """TORCS ended the race by itself (episode, last step)."""

    episode: int
    step: int


class Hello(NamedTuple):
    """A race's bridge announcing itself with the token its TORCS was launched with."""

    episode: int
    token: bytes


def parse(data, length: int, layout: ObsLayout) -> Observation | Bye | Hello:
    """Parse the first ``length`` bytes of ``data`` (any buffer: the datagram as received).

    Raises :class:`ProtocolError` for anything that is not exactly a message of this layout.
    """
    if length < HEADER_BYTES:
        raise ProtocolError(
            f"datagram of {length} bytes is shorter than the {HEADER_BYTES}-byte header"
        )
    magic, version, kind, episode, step = HEADER.unpack_from(data)
    if magic != MAGIC_OBS:
        raise ProtocolError(f"bad magic 0x{magic:08x} (expected 0x{MAGIC_OBS:08x})")
    if version != VERSION:
        raise ProtocolError(f"protocol version {version}, expected {VERSION} (rebuild the bridge)")
    if kind == KIND_BYE:
        if length != HEADER_BYTES:
            raise ProtocolError(f"BYE of {length} bytes, expected {HEADER_BYTES}")
        return Bye(episode, step)
    if kind == KIND_HELLO:
        if length != HELLO.size:
            raise ProtocolError(f"HELLO of {length} bytes, expected {HELLO.size}")
        return Hello(episode, HELLO.unpack_from(data)[-1])
    if kind != KIND_OBS:
        raise ProtocolError(f"unknown message kind {kind}")
    if length < OBS_PAYLOAD_OFFSET:
        raise ProtocolError(
            f"OBS of {length} bytes is shorter than its {OBS_PAYLOAD_OFFSET}-byte header"
        )
    flags, n_track, n_lookahead, image_bytes = OBS_META.unpack_from(data, HEADER_BYTES)
    if n_track != layout.n_track or n_lookahead != layout.n_lookahead:
        raise ProtocolError(
            f"OBS with {n_track} range finders and {n_lookahead} lookaheads, expected "
            f"{layout.n_track} and {layout.n_lookahead}"
        )
    if image_bytes != layout.image_bytes:
        raise ProtocolError(
            f"OBS with a {image_bytes}-byte image, expected {layout.image_bytes} "
            f"({layout.pixels}x{layout.pixels} RGB)"
        )
    if length != layout.size + image_bytes:
        raise ProtocolError(
            f"OBS of {length} bytes, expected {layout.size} + {image_bytes} image bytes"
        )
    values = layout.floats.unpack_from(data, OBS_PAYLOAD_OFFSET)
    # A sum in double precision of float32 values cannot overflow: it is finite iff all are.
    if not math.isfinite(sum(values)):
        raise ProtocolError("OBS holds a non-finite value")
    return Observation(episode, step, flags, values, data)


def encode_act(episode: int, step: int, steer: float, accel: float, brake: float) -> bytes:
    return ACT.pack(MAGIC_CMD, VERSION, KIND_ACT, episode, step, steer, accel, brake)


def encode_end(episode: int, step: int, next_episode: int) -> bytes:
    return END.pack(MAGIC_CMD, VERSION, KIND_END, episode, step, next_episode)


def encode_hello(episode: int, token: bytes) -> bytes:
    """What the bridge sends (the tests forge it)."""
    return HELLO.pack(MAGIC_OBS, VERSION, KIND_HELLO, episode, 0, token)
