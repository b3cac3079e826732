"""``TorcsEnv``: the real TORCS simulator (Debian 1.3.7, console mode) as a TorchRL ``EnvBase``.

The same interface as the procedural stand-in — action table, reward (eq. 12), termination rules,
``track``/``car``/``state`` keys and specs, all from the shared env core — plus the SCR sensor set
under ``"scr"`` in SCR's own units and signs (one packed tensor, or ``("scr", <SCR name>)``
entries with ``named_scr=True``).

One env drives one car in one ``torcs-bin`` process through the bridge robot, in strict lockstep
over a loopback UDP socket this env binds on a free port. A TORCS process runs an event of
``races_per_process`` races: ``reset`` ends the current race and the next race of the event starts
the next episode (a few ms), and a fresh process is launched when the event is used up, after a
fault, or when TORCS ended a race by itself. Faults (no reply within ``receive_timeout_s``, TORCS
exiting) end the episode as truncated, are logged, and the next ``reset`` relaunches TORCS.

With ``pixels=True`` TORCS runs its GUI on a virtual display of its own (Xvfb) and the bridge
renders the driver's view of every observed state itself (see ``bridge/srl_bridge.cpp``), so that
``"pixels"`` (uint8, 3 x 64 x 64) shows the same simulation step as the sensors. Its event's next
race takes GUI TORCS a results screen (one Return key press) and the car's reloading, about 0.25 s.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence

import torch
from tensordict import TensorDict
from torchrl.data import Composite, TensorSpec, Unbounded
from torchrl.envs import EnvBase

from torchrl_srl.envs.actions import (
    ACTION_TABLE,
    NUM_ACTIONS,
    step_action,
    validate_action,
    validate_action_mode,
    validate_controls,
)
from torchrl_srl.envs.closing import EnvClosedError
from torchrl_srl.envs.constants import (
    CAR_DIM,
    CAR_KEY,
    CURVATURE_LOOKAHEAD_M,
    DEFAULT_FRAME_SKIP,
    IMAGE_CHANNELS,
    IMAGE_SIZE,
    NUM_TRACK_SENSORS,
    PIXELS_KEY,
    STATE_KEY,
    TRACK_KEY,
    TRACK_SENSOR_ANGLES_DEG,
    TRACK_SENSOR_RANGE_M,
)
from torchrl_srl.envs.fastpath import CompleteStepMixin
from torchrl_srl.envs.rules import TerminationRules, reward
from torchrl_srl.envs.specs import (
    make_action_spec,
    make_done_spec,
    make_observation_spec,
    make_reward_spec,
)
from torchrl_srl.envs.torcs import protocol
from torchrl_srl.envs.torcs.link import BridgeLink
from torchrl_srl.envs.torcs.paths import TorcsInstall, load_install
from torchrl_srl.envs.torcs.process import VIEW_DISTANCE_FACTOR

SCR_KEY = "scr"
#: What TorcsEnv writes into the receive buffer's client slot: reward, terminated, truncated, done.
_SLOT = struct.Struct("<f???")
#: One batch size object for every tensordict made (each object a step leaves alive is work for
#: the garbage collector in a long rollout).
_UNBATCHED = torch.Size([])


class TorcsFaultError(RuntimeError):
    """TORCS could not be started (or kept failing at reset); the message holds its log tail."""


def make_scr_spec(named: bool, device: torch.device | str | None = None) -> TensorSpec:
    """The ``"scr"`` entry: one float32 tensor of SCR_FLOATS values in ``SCR_FIELDS`` order
    (``named=False``), or one ``("scr", name)`` entry per field (wheelSpinVel 4 wide)."""
    if not named:
        return Unbounded(shape=(protocol.SCR_FLOATS,), dtype=torch.float32, device=device)
    return Composite(
        {
            name: Unbounded(shape=(width,), dtype=torch.float32, device=device)
            for name, width in protocol.SCR_FIELDS
        },
        shape=(),
        device=device,
    )


class TorcsEnv(CompleteStepMixin, EnvBase):
    """One car on a TORCS track, stepped at ``frame_skip`` x 0.02 s per env step.

    Args:
        track: any installed TORCS track by name (``g-track-1``, ``e-track-3``, ``forza``, ...).
        pixels: also observe the driver's-eye camera, ``"pixels"`` uint8 (3, 64, 64), rows top
            first, from the same step as the sensors. Runs GUI TORCS on its own Xvfb display
            (software OpenGL: much slower than console mode, see ``bench/torcs_pixels.py``).
        frame_skip: robot periods (ROBOT_PERIOD_S each) one action is held for.
        rules: termination rules (shared with the stand-in).
        receive_timeout_s: longest wait for TORCS's reply to one step before the episode is
            truncated and TORCS relaunched.
        start_timeout_s: longest wait for a race to start, i.e. the first observation after a
            launch (default: ``receive_timeout_s``; 30 s with ``pixels``, where GUI TORCS walks
            its menus and loads the track's textures first).
        races_per_process: races (episodes) per TORCS process before it is relaunched (default 50).
        track_sensor_angles_deg: the NUM_TRACK_SENSORS range finder angles, + to the left.
        named_scr: the SCR fields as one ``"scr"`` tensor in ``protocol.SCR_FIELDS`` order
            (default; ``protocol.SCR_SLICES[name]`` indexes it), or as separate ``("scr", name)``
            entries. Sixteen more leaves per step cost TorchRL about as much as the whole TORCS
            round trip, hence the packed default.
        bridge_watchdog_s: the bridge exits TORCS after this long without a reply (so an
            abandoned TORCS never lingers); a later step or reset relaunches it.
        torcs_cpus: CPUs the TORCS process may run on (default: any). Lockstep means the env and
            TORCS never run at the same time, so putting TORCS on the CPU the Python process is
            pinned to saves a cross-CPU wake-up per message (``bench/torcs_throughput.py
            --pin-cpu``). This sets TORCS's affinity only, never the caller's.
        view_distance_factor: with ``pixels``, how far the camera sees, in units of 600 m (TORCS's
            ``fov factor``; its fog starts at half that distance). Less is cheaper to draw: the
            default 0.5 (300 m) gives frames that differ from Debian's 2.0 only in faint distant
            scenery, at 25-30% less torcs-bin CPU per step (``bench/torcs_pixels.py``).
        render_threads: with ``pixels``, the rasterizer threads of Mesa's llvmpipe in TORCS
            (``LP_NUM_THREADS``). 0 (default) rasterizes in TORCS's own thread when the bridge reads
            the frame: 15-40% more steps/s than llvmpipe's default of one thread per core on the
            shared 2-core VM, where handing a 64x64 frame to other threads costs more than it saves.
        install_prefix: where the installer put TORCS's private files (default: its default).
        device: where the output tensors live.
        actions: ``"discrete"`` (the paper's six actions) or ``"continuous"``: a float32 (2,)
            (steering, acceleration/brake) in [-1, 1], handed to TORCS as they are.

    The car starts at TORCS's grid position; physics is deterministic, so episodes differ by the
    actions only (``set_seed`` is accepted for the TorchRL interface and has nothing to draw).
    """

    batch_locked = True
    # The bridge repeats each action frame_skip times itself. Without this flag TorchRL 0.15 wraps
    # any env with a ``frame_skip`` attribute > 1 in a FrameSkipTransform (skipping twice).
    _has_frame_skip = True

    def __init__(
        self,
        track: str = "g-track-1",
        *,
        pixels: bool = False,
        frame_skip: int = DEFAULT_FRAME_SKIP,
        rules: TerminationRules | None = None,
        receive_timeout_s: float = 10.0,
        start_timeout_s: float | None = None,
        races_per_process: int | None = None,
        track_sensor_angles_deg: Sequence[float] = TRACK_SENSOR_ANGLES_DEG,
        named_scr: bool = False,
        bridge_watchdog_s: float = 300.0,
        torcs_cpus: Sequence[int] | None = None,
        view_distance_factor: float = VIEW_DISTANCE_FACTOR,
        render_threads: int = 0,
        install_prefix: str | None = None,
        device: torch.device | str | None = None,
        actions: str = "discrete",
    ) -> None:
        validate_action_mode(actions)
        if not isinstance(pixels, bool):
            raise ValueError(f"pixels must be a bool, got {pixels!r}")
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, int) or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive int, got {frame_skip!r}")
        if not (isinstance(receive_timeout_s, (int, float)) and receive_timeout_s > 0):
            raise ValueError(f"receive_timeout_s must be > 0 s, got {receive_timeout_s!r}")
        if start_timeout_s is None:
            start_timeout_s = 30.0 if pixels else receive_timeout_s
        if not (isinstance(start_timeout_s, (int, float)) and start_timeout_s > 0):
            raise ValueError(f"start_timeout_s must be > 0 s, got {start_timeout_s!r}")
        if not (isinstance(bridge_watchdog_s, (int, float)) and bridge_watchdog_s > 0):
            raise ValueError(f"bridge_watchdog_s must be > 0 s, got {bridge_watchdog_s!r}")
        if races_per_process is None:
            races_per_process = 50
        if (
            isinstance(races_per_process, bool)
            or not isinstance(races_per_process, int)
            or races_per_process < 1
        ):
            raise ValueError(f"races_per_process must be a positive int, got {races_per_process!r}")
        if rules is not None and not isinstance(rules, TerminationRules):
            raise ValueError(f"rules must be a TerminationRules, got {type(rules).__name__}")
        angles = tuple(float(a) for a in track_sensor_angles_deg)
        if len(angles) != NUM_TRACK_SENSORS or not all(-180.0 <= a <= 180.0 for a in angles):
            raise ValueError(
                f"track_sensor_angles_deg must be {NUM_TRACK_SENSORS} angles in [-180, 180], "
                f"got {track_sensor_angles_deg!r}"
            )
        if isinstance(view_distance_factor, bool) or not (
            isinstance(view_distance_factor, (int, float)) and view_distance_factor > 0
        ):
            raise ValueError(f"view_distance_factor must be > 0, got {view_distance_factor!r}")
        if (
            isinstance(render_threads, bool)
            or not isinstance(render_threads, int)
            or render_threads < 0
        ):
            raise ValueError(f"render_threads must be an int >= 0, got {render_threads!r}")
        cpus = None
        if torcs_cpus is not None:
            cpus = frozenset(torcs_cpus)
            available = os.sched_getaffinity(0)
            if not cpus or not all(isinstance(c, int) for c in cpus) or not cpus <= available:
                raise ValueError(
                    f"torcs_cpus must be a non-empty set of the CPUs this process may use "
                    f"({sorted(available)}), got {torcs_cpus!r}"
                )
        # Load the installation before EnvBase is set up: a missing robot is the likeliest error.
        self._install: TorcsInstall = load_install(install_prefix)
        super().__init__(device=device, batch_size=torch.Size([]))
        self.track = track
        self.actions = actions
        self.frame_skip = frame_skip
        self.rules = rules if rules is not None else TerminationRules()
        self.receive_timeout_s = float(receive_timeout_s)
        self.races_per_process = races_per_process
        self.pixels = pixels
        self.layout = protocol.ObsLayout(
            NUM_TRACK_SENSORS, len(CURVATURE_LOOKAHEAD_M), IMAGE_SIZE if pixels else 0
        )
        bridge_env = {
            "SRL_BRIDGE_FRAME_SKIP": str(frame_skip),
            "SRL_BRIDGE_WATCHDOG_S": repr(float(bridge_watchdog_s)),
            "SRL_BRIDGE_TRACK_ANGLES": ",".join(repr(a) for a in angles),
            "SRL_BRIDGE_LOOKAHEAD": ",".join(repr(float(d)) for d in CURVATURE_LOOKAHEAD_M),
            "SRL_BRIDGE_RANGE_M": repr(TRACK_SENSOR_RANGE_M),
            "SRL_BRIDGE_PIXELS": str(self.layout.pixels),
        }
        if pixels:
            bridge_env["LP_NUM_THREADS"] = str(render_threads)

        self.observation_spec = make_observation_spec(
            (),
            pixels=pixels,
            extra={SCR_KEY: make_scr_spec(named_scr, self.device)},
            device=self.device,
        )
        self.action_spec = make_action_spec((), self.device, actions=actions)
        self.reward_spec = make_reward_spec((), self.device)
        self.done_spec = make_done_spec((), self.device)

        self._link = BridgeLink(
            self._install,
            track,
            layout=self.layout,
            bridge_env=bridge_env,
            races_per_process=races_per_process,
            receive_timeout_s=self.receive_timeout_s,
            start_timeout_s=float(start_timeout_s),
            torcs_cpus=cpus,
            view_distance_factor=float(view_distance_factor),
        )
        # Every tensor of a step is a view of the datagram's receive buffer (never reused): one
        # float32 view split in one call into the header words (unused), car, track_pos, angle,
        # speed, distance, elapsed, track, curvature ahead, SCR block (protocol.h's order), the
        # image and padding (unused: the image is viewed as bytes), the reward slot and the flag
        # word; then one bool view of the flag bytes (terminated, truncated, done).
        layout = self.layout
        self._slot = layout.client_slot_offset
        self._sizes = [protocol.OBS_PAYLOAD_OFFSET // 4, CAR_DIM, 1, 1, 1, 1, 1]
        self._sizes += [layout.n_track, layout.n_lookahead, protocol.SCR_FLOATS]
        self._sizes += [(self._slot - layout.size) // 4, 1, 1]
        self._scr_slices = list(protocol.SCR_SLICES.items()) if named_scr else None
        self._cpu = self.device is None or self.device.type == "cpu"

    # --- TorchRL interface -----------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self._seed = seed

    def _reset(self, tensordict: TensorDict | None = None, **kwargs) -> TensorDict:
        link = self._open_link()
        for attempt in range(1, 4):
            obs = link.begin(link.episode + 1)
            if isinstance(obs, protocol.Observation):
                return self._tensordict(obs.data, 0.0, False, False, with_reward=False)
            link.fault(f"no first observation at reset (attempt {attempt}): {obs}")
        hint = (
            " (pixels=True needs OpenGL on the virtual display: Mesa's libgl1-mesa-dri, from "
            "`python -m torchrl_srl.envs.torcs.install`)"
            if self.pixels
            else ""
        )
        raise TorcsFaultError(
            f"TORCS did not start an episode in 3 launches{hint}; log:\n{link.torcs.log_tail()}"
        )

    def _step(self, tensordict: TensorDict) -> TensorDict:
        action = step_action(tensordict)
        if self.actions == "continuous":
            steer, accel_brake = (float(c) for c in validate_controls(action, ()))
        else:
            # Fast path for the canonical int64 scalar; anything else goes through the check.
            index = action.item() if action.dtype is torch.int64 and action.dim() == 0 else -1
            if not 0 <= index < NUM_ACTIONS:
                index = int(validate_action(action, ()))
            steer, accel_brake = ACTION_TABLE[index]
        link = self._open_link()
        obs = link.act(steer, max(accel_brake, 0.0), max(-accel_brake, 0.0))
        if not isinstance(obs, protocol.Observation):
            # A fault: the episode ends here, truncated, with the last observation and no reward
            # (in a copy of its buffer: the last step's tensors stay as they were).
            link.fault(obs)
            return self._tensordict(bytearray(link.last_observation.data), 0.0, False, True)
        # The shared rules on this step's values as Python floats (one car: no tensor ops).
        values = obs.values
        angle = values[protocol.F_ANGLE]
        speed = values[protocol.F_SPEED_MPS]
        lap_complete = bool(obs.flags & protocol.FLAG_LAP_COMPLETE)
        terminated = self.rules.terminated(angle, speed, values[protocol.F_ELAPSED_S], lap_complete)
        # TORCS's own rules taking the car out is not a state the agent could learn to avoid.
        truncated = bool(obs.flags & protocol.FLAG_CAR_OUT) or self.rules.truncated(obs.step)
        rew = reward(speed, angle, values[protocol.F_TRACK_POS])
        return self._tensordict(obs.data, rew, terminated, truncated)

    @property
    def garbled_datagrams(self) -> int:
        """Datagrams the parser rejected (each logged as a warning)."""
        return self._link.garbled_datagrams

    @property
    def stale_datagrams(self) -> int:
        """Well-formed datagrams for another episode or step, discarded."""
        return self._link.stale_datagrams

    @property
    def faults(self) -> int:
        """Episodes broken off by a timeout or an exit of TORCS (each logged)."""
        return self._link.faults

    @property
    def torcs_pid(self) -> int | None:
        """The pid of the running ``torcs-bin`` (its own process group), or None."""
        return self._link.torcs.pid if self._link.torcs.alive() else None

    # --- tensordicts -----------------------------------------------------------------------------
    # Built with TensorDict._new_unsafe (nested=False: no value is a dict) from views of the step's receive buffer: the public
    # constructor's checks, and a tensor per value, cost more than the whole TORCS round trip
    # (bench/torcs_throughput.py). The entries are exactly the specs' keys, dtypes and shapes
    # (tests/envs/torcs/test_torcs_env.py checks that against EnvBase's own completion pass, which
    # CompleteStepMixin skips).
    def _tensordict(
        self,
        data: bytearray,
        rew: float,
        terminated: bool,
        truncated: bool,
        *,
        with_reward: bool = True,
    ) -> TensorDict:
        _SLOT.pack_into(data, self._slot, rew, terminated, truncated, terminated or truncated)
        floats = torch.frombuffer(data, dtype=torch.float32).split_with_sizes(self._sizes)
        _, car, track_pos, angle, speed, distance, _, track, curvature, scr, _, rew_t, _ = floats
        flags = torch.frombuffer(data, dtype=torch.bool, count=3, offset=self._slot + 4)
        terminated_t, truncated_t, done_t = flags.split_with_sizes((1, 1, 1))
        unscalar = _UNBATCHED
        state = TensorDict._new_unsafe(
            {
                "track_pos": track_pos,
                "angle": angle,
                "speed_mps": speed,
                "distance_m": distance,
                "curvature_ahead": curvature,
            },
            batch_size=unscalar,
            nested=False,
        )
        if self._scr_slices is not None:
            scr = TensorDict._new_unsafe(
                {name: scr[s] for name, s in self._scr_slices}, batch_size=unscalar, nested=False
            )
        entries = {
            TRACK_KEY: track,
            CAR_KEY: car,
            STATE_KEY: state,
            SCR_KEY: scr,
            "terminated": terminated_t,
            "truncated": truncated_t,
            "done": done_t,
        }
        if with_reward:
            entries["reward"] = rew_t
        if self.pixels:  # the wire's rows x columns x RGB, as channels first
            layout = self.layout
            image = torch.frombuffer(
                data, dtype=torch.uint8, count=layout.image_bytes, offset=layout.size
            )
            entries[PIXELS_KEY] = image.view(IMAGE_SIZE, IMAGE_SIZE, IMAGE_CHANNELS).permute(
                2, 0, 1
            )
        td = TensorDict._new_unsafe(entries, batch_size=unscalar, nested=False)
        return td if self._cpu else td.to(self.device)

    def _open_link(self) -> BridgeLink:
        link = self.__dict__.get("_link")
        if link is None:
            raise EnvClosedError(self)
        return link

    def close(self, *, raise_if_closed: bool = True) -> None:
        link = self.__dict__.pop("_link", None)
        if link is not None:
            link.close()
        super().close(raise_if_closed=raise_if_closed)

    def __del__(self) -> None:
        link = self.__dict__.get("_link")
        if link is not None:
            link.close()
