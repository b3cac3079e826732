"""The client end of the bridge: a loopback UDP socket, the TORCS process, strict lockstep.

``BridgeLink`` knows nothing of TorchRL. It starts episodes (the next race of the TORCS event, or a
fresh TORCS), sends one action per step and returns the observation for exactly that step; every
other datagram is counted and dropped, so a late or stale message is never taken for the current
step. Only the bridge is listened to: each TORCS is launched with a fresh random token, each race's
bridge sends it back in a HELLO, and from then on datagrams from any other address count as
stale. Anything that goes wrong comes back as a string saying why, so that the env can end the
episode as truncated; :meth:`fault` then logs it and stops TORCS, and the next :meth:`begin`
launches a new one.
"""

from __future__ import annotations

import hmac
import logging
import secrets
import socket
import struct
import time

from torchrl_srl.envs.torcs import protocol
from torchrl_srl.envs.torcs.paths import TorcsInstall
from torchrl_srl.envs.torcs.process import VIEW_DISTANCE_FACTOR, TorcsProcess

log = logging.getLogger(__name__)

#: How often a blocked receive wakes up to check whether TORCS is still running.
POLL_S = 0.05


class BridgeLink:
    """One TORCS process and the socket it talks to; plain attributes (no nn.Module overhead)."""

    def __init__(
        self,
        install: TorcsInstall,
        track: str,
        *,
        layout: protocol.ObsLayout,
        bridge_env: dict[str, str],
        races_per_process: int,
        receive_timeout_s: float,
        start_timeout_s: float,
        torcs_cpus: frozenset[int] | None = None,
        view_distance_factor: float = VIEW_DISTANCE_FACTOR,
    ) -> None:
        self.layout = layout
        self.races_per_process = races_per_process
        self.receive_timeout_s = receive_timeout_s
        self.start_timeout_s = start_timeout_s
        # TorcsProcess checks the track before anything is created.
        self.torcs = TorcsProcess(
            install, track, races_per_process, torcs_cpus, layout.pixels, view_distance_factor
        )
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))  # loopback only, a free port: no clash between envs
        # A blocking socket whose receives give up after POLL_S (SO_RCVTIMEO): with Python's own
        # socket timeout every sendto and recvfrom would first poll() the socket, two more
        # system calls per step.
        seconds = int(POLL_S)
        microseconds = round((POLL_S - seconds) * 1e6)
        self.sock.setsockopt(
            socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("@ll", seconds, microseconds)
        )
        self.bridge_env = {**bridge_env, "SRL_BRIDGE_ADDR": f"127.0.0.1:{self.port}"}
        self.token = b""  # the running TORCS's token
        self.peer: tuple[str, int] | None = None  # the current race's bridge, once it said HELLO
        self.episode = 0
        self.step = 0  # the step of the last OBS received, the one the bridge waits on
        self.awaiting_reply = False  # the bridge blocks on our reply to OBS(episode, step)
        self.races_left = 0
        self.last_observation: protocol.Observation | None = None
        #: Datagrams the parser rejected, stale ones discarded, faults recovered from.
        self.garbled_datagrams = 0
        self.stale_datagrams = 0
        self.faults = 0

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def begin(self, episode: int) -> protocol.Observation | str:
        """Start ``episode`` and return its first observation (step 0)."""
        if self.awaiting_reply and self.races_left > 0 and self.torcs.alive():
            # The bridge waits on our reply: end this race, the event's next one starts `episode`.
            self.send(protocol.encode_end(self.episode, self.step, episode))
            self.races_left -= 1
        else:
            self.token = secrets.token_bytes(protocol.TOKEN_BYTES)
            env = {"SRL_BRIDGE_EPISODE": str(episode), "SRL_BRIDGE_TOKEN": self.token.hex()}
            try:
                self.torcs.launch({**self.bridge_env, **env})
            except OSError as err:
                return f"cannot start torcs-bin: {err}"
            self.races_left = self.races_per_process - 1
        self.peer = None  # the next race's bridge has a socket of its own
        self.awaiting_reply = False
        self.episode = episode
        return self.receive(0)

    def act(self, steer: float, accel: float, brake: float) -> protocol.Observation | str:
        """Send the action for the current step; return the next step's observation."""
        if not self.awaiting_reply:
            raise RuntimeError("no episode is running: call reset() first")
        self.send(protocol.encode_act(self.episode, self.step, steer, accel, brake))
        return self.receive(self.step + 1)

    def send(self, message: bytes) -> None:
        if self.peer is not None:
            self.sock.sendto(message, self.peer)

    def receive(self, step: int) -> protocol.Observation | str:
        """Wait for OBS(self.episode, step); return it, or a string saying why it did not come."""
        episode = self.episode
        timeout_s = self.start_timeout_s if step == 0 else self.receive_timeout_s
        deadline = time.monotonic() + timeout_s
        layout = self.layout
        sock = self.sock
        # One spare byte: an oversized datagram reaches the parser whole.
        size = layout.size + layout.image_bytes + 1
        while True:
            # A fresh buffer per datagram: the tensors handed out are views of it.
            buffer = bytearray(layout.receive_bytes)
            try:
                length, peer = sock.recvfrom_into(buffer, size)
            except BlockingIOError:  # POLL_S passed without a datagram
                if step == 0:
                    self.torcs.press_start()  # GUI mode: walk the menus to the race
                if not self.torcs.alive():
                    return f"torcs-bin exited with status {self.torcs.exit_status()}"
                if time.monotonic() > deadline:
                    return f"no reply for step {step} within {timeout_s} s"
                continue
            except ConnectionRefusedError:
                continue
            try:
                message = protocol.parse(buffer, length, layout)
            except protocol.ProtocolError as err:
                self.garbled_datagrams += 1
                log.warning(
                    "TorcsEnv: rejected datagram #%d (%d bytes from %s): %s",
                    self.garbled_datagrams,
                    length,
                    peer,
                    err,
                )
                continue
            if self.peer is None:
                if isinstance(message, protocol.Hello) and message.episode == episode:
                    if hmac.compare_digest(message.token, self.token):
                        self.peer = peer
                        continue
                    self.garbled_datagrams += 1
                    log.warning("TorcsEnv: rejected a HELLO from %s with a wrong token", peer)
                    continue
                self.stale_datagrams += 1  # nothing counts before the bridge said HELLO
                continue
            if (
                peer != self.peer
                or message.episode != episode
                or isinstance(message, protocol.Hello)
                or (isinstance(message, protocol.Observation) and message.step != step)
            ):
                self.stale_datagrams += 1
                continue
            if isinstance(message, protocol.Bye):
                self.awaiting_reply = False
                return f"TORCS ended the race by itself after step {message.step}"
            self.step = step
            self.awaiting_reply = True
            self.last_observation = message
            return message

    def fault(self, reason: str) -> None:
        """Log why the episode broke off and stop TORCS; the next :meth:`begin` relaunches it."""
        self.faults += 1
        status = self.torcs.exit_status()
        log.warning(
            "TorcsEnv fault #%d: %s; torcs-bin %s; relaunching at the next reset. Log tail:\n%s",
            self.faults,
            reason,
            "still running" if status is None else f"exit status {status}",
            self.torcs.log_tail(),
        )
        self.torcs.stop()
        self.awaiting_reply = False

    def close(self) -> None:
        self.torcs.close()
        self.sock.close()
