"""BridgeLink against a scripted stand-in for the bridge: whom the client listens to."""

import socket
import threading

import pytest

from tests.envs.torcs.test_torcs_protocol import obs_datagram
from torchrl_srl.envs.torcs import protocol
from torchrl_srl.envs.torcs.link import BridgeLink
from torchrl_srl.envs.torcs.paths import load_install

pytestmark = pytest.mark.torcs

LAYOUT = protocol.ObsLayout(n_track=19, n_lookahead=3)


@pytest.fixture
def link():
    link = BridgeLink(
        load_install(),
        "g-track-1",
        layout=LAYOUT,
        bridge_env={},
        races_per_process=1,
        receive_timeout_s=2.0,
        start_timeout_s=2.0,
    )
    yield link
    link.close()


def test_only_the_datagrams_of_the_bridge_that_said_hello_with_the_token_count(link):
    def launch(env):
        # What a local forger and then the real bridge send: the forger knows the port, the
        # episode and the step, but not the token TORCS was started with.
        token = bytes.fromhex(env["SRL_BRIDGE_TOKEN"])
        client = ("127.0.0.1", link.port)
        forger, bridge = (
            socket.socket(type=socket.SOCK_DGRAM),
            socket.socket(type=socket.SOCK_DGRAM),
        )
        forged = obs_datagram(1, 0, values=[123.0] * LAYOUT.n_floats)
        forger.sendto(protocol.encode_hello(1, bytes(protocol.TOKEN_BYTES)), client)
        forger.sendto(forged, client)
        bridge.sendto(protocol.encode_hello(1, token), client)
        forger.sendto(forged, client)
        bridge.sendto(obs_datagram(1, 0, values=[1.0] * LAYOUT.n_floats), client)
        threading.Timer(1.0, lambda: (forger.close(), bridge.close())).start()

    link.torcs.launch = launch
    link.torcs.alive = lambda: True
    observation = link.begin(1)
    assert isinstance(observation, protocol.Observation), observation
    assert observation.values[0] == 1.0  # the bridge's, not the forger's 123
    assert link.garbled_datagrams == 1  # the HELLO with the wrong token
    assert link.stale_datagrams == 2  # the forged observations, before and after the HELLO
