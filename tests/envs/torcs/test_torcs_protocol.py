"""The wire format: both sides agree, valid messages parse, anything else is a ProtocolError."""

import math
import re
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torchrl_srl.envs.torcs import protocol
from torchrl_srl.envs.torcs.paths import BRIDGE_SOURCE_DIR

LAYOUT = protocol.ObsLayout(n_track=19, n_lookahead=3)


def c_defines() -> dict[str, int]:
    text = (BRIDGE_SOURCE_DIR / "protocol.h").read_text()
    defines = {}
    for name, value in re.findall(r"^#define (SRL_\w+) (\S+)", text, re.M):
        if re.fullmatch(r"0x[0-9a-f]+u?|\d+u?", value):
            defines[name] = int(value.rstrip("u"), 0)
    defines["SRL_OBS_FIXED_FLOATS"] = defines["SRL_CORE_FLOATS"] + defines["SRL_SCR_FLOATS"]
    return defines


def test_c_header_and_python_state_the_same_format():
    c = c_defines()
    assert c["SRL_MAGIC_OBS"] == protocol.MAGIC_OBS
    assert c["SRL_MAGIC_CMD"] == protocol.MAGIC_CMD
    assert c["SRL_VERSION"] == protocol.VERSION
    for kind in ("OBS", "BYE", "ACT", "END", "HELLO"):
        assert c[f"SRL_KIND_{kind}"] == getattr(protocol, f"KIND_{kind}")
    assert c["SRL_HEADER_BYTES"] == protocol.HEADER.size
    assert c["SRL_OBS_META_BYTES"] == protocol.OBS_META.size
    assert c["SRL_ACT_BYTES"] == protocol.ACT.size
    assert c["SRL_END_BYTES"] == protocol.END.size
    assert c["SRL_TOKEN_BYTES"] == protocol.TOKEN_BYTES
    assert c["SRL_HEADER_BYTES"] + c["SRL_TOKEN_BYTES"] == protocol.HELLO.size
    for flag in ("FIRST", "LAP_COMPLETE", "CAR_OUT"):
        assert c[f"SRL_FLAG_{flag}"] == getattr(protocol, f"FLAG_{flag}")
    for field in ("SPEED_X", "WHEEL_SPIN", "TRACK_POS", "ANGLE", "SPEED_MPS", "DISTANCE_M"):
        assert c[f"SRL_F_{field}"] == getattr(protocol, f"F_{field}")
    assert c["SRL_F_ELAPSED_S"] == protocol.F_ELAPSED_S
    assert c["SRL_CORE_FLOATS"] == protocol.CORE_FLOATS
    assert c["SRL_SCR_FLOATS"] == protocol.SCR_FLOATS
    assert c["SRL_MAX_TRACK"] == protocol.MAX_TRACK
    assert c["SRL_MAX_LOOKAHEAD"] == protocol.MAX_LOOKAHEAD
    assert c["SRL_MAX_PIXELS"] == protocol.MAX_PIXELS
    # The SCR block: protocol.h's SRL_S_<NAME> offsets are the Python field order.
    snake = {name: re.sub(r"(?<!^)(?=[A-Z])", "_", name).upper() for name, _ in protocol.SCR_FIELDS}
    for name, index in protocol.SCR_SLICES.items():
        assert c[f"SRL_S_{snake[name]}"] == index.start, name


def obs_datagram(episode=3, step=7, flags=0, values=None, layout=LAYOUT, image=b"") -> bytes:
    if values is None:
        values = [float(i) for i in range(layout.n_floats)]
    return (
        protocol.HEADER.pack(protocol.MAGIC_OBS, protocol.VERSION, protocol.KIND_OBS, episode, step)
        + protocol.OBS_META.pack(flags, layout.n_track, layout.n_lookahead, len(image))
        + struct.pack(f"<{len(values)}f", *values)
        + image
    )


def parse_bytes(data: bytes, layout=LAYOUT):
    buffer = bytearray(layout.receive_bytes)  # as the client receives it
    buffer[: len(data)] = data
    return protocol.parse(buffer, len(data), layout)


def test_valid_observation_parses_to_its_values():
    message = parse_bytes(obs_datagram(flags=protocol.FLAG_LAP_COMPLETE))
    assert isinstance(message, protocol.Observation)
    assert (message.episode, message.step, message.flags) == (3, 7, protocol.FLAG_LAP_COMPLETE)
    assert list(message.values) == [float(i) for i in range(LAYOUT.n_floats)]
    assert LAYOUT.image == slice(LAYOUT.size, LAYOUT.size)


def test_camera_image_is_carried_after_the_values():
    layout = protocol.ObsLayout(LAYOUT.n_track, LAYOUT.n_lookahead, pixels=2)
    image = bytes(range(12))
    message = parse_bytes(obs_datagram(layout=layout, image=image), layout)
    assert bytes(message.data[layout.image]) == image
    assert list(message.values) == [float(i) for i in range(layout.n_floats)]


def test_image_of_the_wrong_size_is_rejected_with_both_sizes():
    layout = protocol.ObsLayout(LAYOUT.n_track, LAYOUT.n_lookahead, pixels=2)
    with pytest.raises(protocol.ProtocolError, match="3-byte image, expected 12"):
        parse_bytes(obs_datagram(layout=layout, image=b"abc"), layout)
    with pytest.raises(protocol.ProtocolError, match="expected 0"):
        parse_bytes(obs_datagram(image=b"abc"))


def test_bye_parses():
    data = protocol.HEADER.pack(protocol.MAGIC_OBS, protocol.VERSION, protocol.KIND_BYE, 4, 9)
    assert parse_bytes(data) == protocol.Bye(4, 9)


def test_hello_parses_to_its_token_and_a_short_one_is_rejected():
    token = bytes(range(protocol.TOKEN_BYTES))
    assert parse_bytes(protocol.encode_hello(4, token)) == protocol.Hello(4, token)
    with pytest.raises(protocol.ProtocolError, match="HELLO of 31 bytes, expected 32"):
        parse_bytes(protocol.encode_hello(4, token)[:-1])


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "shorter than the 16-byte header"),
        (obs_datagram()[:10], "shorter than the 16-byte header"),
        (obs_datagram()[:20], "shorter than its 28-byte header"),
        (obs_datagram()[:-1], "expected"),
        (obs_datagram() + b"\x00", "expected"),
        (b"XXXX" + obs_datagram()[4:], "bad magic"),
        (obs_datagram()[:4] + b"\x09\x00" + obs_datagram()[6:], "protocol version 9"),
        (obs_datagram()[:6] + b"\x07\x00" + obs_datagram()[8:], "unknown message kind 7"),
        (obs_datagram(layout=protocol.ObsLayout(18, 3)), "18 range finders"),
        (obs_datagram(values=[float("nan")] * LAYOUT.n_floats), "non-finite"),
        (obs_datagram()[:-4] + b"\x00\x00\x80\x7f", "non-finite"),  # last value +inf
    ],
)
def test_malformed_datagram_is_rejected_with_the_reason(data, reason):
    with pytest.raises(protocol.ProtocolError, match=re.escape(reason)):
        parse_bytes(data)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_fuzzed_bytes_never_crash_the_parser(data):
    try:
        message = parse_bytes(data)
    except protocol.ProtocolError:
        return
    assert isinstance(message, (protocol.Observation, protocol.Bye, protocol.Hello))


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, LAYOUT.size - 1), st.integers(0, 255)), max_size=6),
    st.integers(0, LAYOUT.size + 8),
)
def test_corrupted_observations_parse_or_are_rejected(edits, cut):
    data = bytearray(obs_datagram())
    for index, value in edits:
        data[index] = value
    data = bytes(data[:cut])
    try:
        message = parse_bytes(data)
    except protocol.ProtocolError:
        return
    # Whatever got through is a complete, finite message of the expected layout.
    if isinstance(message, protocol.Observation):
        assert len(message.values) == LAYOUT.n_floats
        assert all(math.isfinite(v) for v in message.values)


def test_commands_have_the_sizes_the_bridge_expects():
    act = protocol.encode_act(1, 2, -0.5, 0.2, 0.0)
    end = protocol.encode_end(1, 2, 3)
    assert len(act) == protocol.ACT.size == 28
    assert len(end) == protocol.END.size == 20
    assert protocol.HEADER.unpack_from(act) == (
        protocol.MAGIC_CMD,
        protocol.VERSION,
        protocol.KIND_ACT,
        1,
        2,
    )
    assert protocol.END.unpack(end)[-1] == 3


def test_layout_rejects_impossible_counts():
    with pytest.raises(ValueError, match="n_track"):
        protocol.ObsLayout(0, 3)
    with pytest.raises(ValueError, match="n_lookahead"):
        protocol.ObsLayout(19, 99)


@pytest.mark.parametrize("pixels", [0, 1, 2, 64])
def test_client_slot_lies_past_any_datagram_the_client_receives(pixels):
    layout = protocol.ObsLayout(LAYOUT.n_track, LAYOUT.n_lookahead, pixels)
    # The link receives at most one byte more than the longest valid datagram.
    assert layout.client_slot_offset >= layout.size + layout.image_bytes + 1
    assert layout.client_slot_offset % 4 == 0 and layout.receive_bytes % 4 == 0
    assert layout.receive_bytes - layout.client_slot_offset == protocol.CLIENT_SLOT_BYTES
