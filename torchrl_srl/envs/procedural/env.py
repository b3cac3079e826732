"""The procedural racing stand-in as a batched TorchRL ``EnvBase``.

It composes the parts: :mod:`.track` (geometry), :mod:`.dynamics` (the car), :mod:`.sensors` (range
finders), :mod:`.camera` (pixels), and the shared core (:mod:`torchrl_srl.envs.rules` for reward eq.
12 and termination, :mod:`torchrl_srl.envs.actions` for the six actions, :mod:`torchrl_srl.envs.specs`
for the interface TorcsEnv shares).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import torch
from tensordict import NestedKey, TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from torchrl_srl.envs.actions import (
    action_table,
    step_action,
    validate_action,
    validate_action_mode,
    validate_controls,
)
from torchrl_srl.envs.closing import EnvClosedError
from torchrl_srl.envs.constants import (
    ANGLE_KEY,
    CAR_KEY,
    CURVATURE_KEY,
    CURVATURE_LOOKAHEAD_M,
    DEFAULT_FRAME_SKIP,
    DISTANCE_KEY,
    PIXELS_KEY,
    ROBOT_PERIOD_S,
    SPEED_KEY,
    STATE_KEY,
    TRACK_KEY,
    TRACK_POS_KEY,
)
from torchrl_srl.envs.fastpath import CompleteStepMixin
from torchrl_srl.envs.procedural import dynamics
from torchrl_srl.envs.procedural.camera import Camera
from torchrl_srl.envs.procedural.dynamics import CarParams, CarState
from torchrl_srl.envs.procedural.sensors import RangeFinders
from torchrl_srl.envs.procedural.track import Track, TrackLayout, make_track
from torchrl_srl.envs.rules import TerminationRules, reward
from torchrl_srl.envs.specs import (
    make_action_spec,
    make_done_spec,
    make_observation_spec,
    make_reward_spec,
)


class ProceduralRacingEnv(CompleteStepMixin, EnvBase):
    """B cars racing (independently, no collisions) on one track, with the paper's three sensors.

    Args:
        track: a name from :data:`~torchrl_srl.envs.procedural.track.TRACK_NAMES` (``track1`` ..
            ``track4``, ``pretrain``), ``"torcs:<name>"`` for a layout read from Debian's
            torcs-data, a path to a TORCS track ``.xml``, or a ``TrackLayout``/``Track``.
        batch_size: number of cars B (an int or ``(B,)``).
        pixels: render the camera (``pixels`` key); off is faster.
        device: where all state and outputs live (CPU or CUDA).
        frame_skip: robot periods (0.02 s, as in TORCS) per env step; one action holds for
            ``frame_skip * 0.02`` s. Default :data:`~torchrl_srl.envs.constants.DEFAULT_FRAME_SKIP`.
        rules: termination thresholds and the step limit (:class:`TerminationRules`).
        car: car parameters (:class:`~torchrl_srl.envs.procedural.dynamics.CarParams`).
        random_start: start each episode at a uniformly drawn distance along the lap instead of
            on the start line (more varied data, e.g. for pre-training).
        runoff_m: width of the run-off area beyond each road edge, where a barrier stops the car
            (speed 0, so the episode ends once the grace period is over). Real circuits (and
            TORCS's) are walled; without a barrier a car could leave the road arbitrarily far and
            the |d_c| term of eq. (12) would grow without bound.
        actions: ``"discrete"`` (the paper's six actions) or ``"continuous"`` (steering and
            acceleration/brake in [-1, 1], as TORCS takes them).
        start_noise: draw the start's lateral offset (up to 10% of the half width) and heading
            (up to 3 degrees) from the env's seed; ``False`` starts exactly on the centre line.

    Observations (every key in :mod:`torchrl_srl.envs.constants`): ``pixels`` uint8 (B, 3, 64, 64);
    ``track`` float32 (B, 19), metres to the road edge along beams at -90..90 degrees (positive
    left), 200 m range, all -1 off the road; ``car`` float32 (B, 5): speed (m/s) and the spin of
    the four wheels (rad/s, FR FL RR RL). How these are scaled for the network is stated once, in
    :mod:`torchrl_srl.envs.normalisation`. Ground truth under ``("state", ...)``: d_c
    (``track_pos``, +-1 at the edges, positive left), alpha (``angle``, car heading minus track
    heading), speed, distance from the start line, curvature (1/m, positive left) 0/50/100 m ahead.

    Action: ``Categorical(6)`` into :data:`torchrl_srl.envs.actions.ACTION_TABLE`, or with
    ``actions="continuous"`` a ``Bounded`` (B, 2) (steer, accel/brake) in [-1, 1]. Reward: eq. (12)
    after the step. ``terminated``: wrong way (cos alpha < 0), stopped after the grace period, or
    lap complete (driven one lap length along the track since the episode began); ``truncated``:
    the step limit. Partial resets through ``"_reset"`` re-draw only the cars being reset.

    >>> env = ProceduralRacingEnv("track1", batch_size=2, pixels=False)
    >>> _ = env.set_seed(0)  # returns the next seed, as TorchRL envs do
    >>> rollout = env.rollout(3, break_when_any_done=False)  # random actions
    >>> rollout["next", "reward"].shape, rollout["track"].shape
    (torch.Size([2, 3, 1]), torch.Size([2, 3, 19]))
    """

    # frame_skip is implemented here (each step integrates frame_skip robot periods of dynamics);
    # without this flag EnvBase's metaclass would wrap the env in a FrameSkipTransform that
    # repeats every step frame_skip times.
    _has_frame_skip = True

    # The per-car simulation state, reassigned a dozen times a step: set as plain attributes,
    # past nn.Module's __setattr__ (EnvBase is a Module; its checks cost ~8 us a set, ~0.1 ms
    # a step). None of these is a parameter, buffer or submodule.
    _SIM_STATE = frozenset(
        {
            "_car",
            "_index",
            "_s",
            "_progress",
            "_elapsed",
            "_steps",
            "_on_road",
            "_angle",
            "_last_obs",
            "_pending",
            "_placed",
        }
    )

    def __setattr__(self, name: str, value) -> None:
        if name in self._SIM_STATE:
            object.__setattr__(self, name, value)
        else:
            super().__setattr__(name, value)

    def __init__(
        self,
        track: str | TrackLayout | Track = "track1",
        *,
        batch_size: int | Sequence[int] = 1,
        pixels: bool = True,
        device: torch.device | str | None = None,
        frame_skip: int = DEFAULT_FRAME_SKIP,
        rules: TerminationRules | None = None,
        car: CarParams | None = None,
        random_start: bool = False,
        start_noise: bool = True,
        runoff_m: float = 5.0,
        actions: str = "discrete",
    ) -> None:
        batch = _batch_size(batch_size)
        self.actions = validate_action_mode(actions)
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, int) or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive int, got {frame_skip!r}")
        super().__init__(device=torch.device(device or "cpu"), batch_size=batch)
        self.track = make_track(track, self.device)
        self.pixels = bool(pixels)
        self.frame_skip = frame_skip
        self.dt_s = ROBOT_PERIOD_S * frame_skip
        self.rules = rules if rules is not None else TerminationRules()
        self.car_params = car if car is not None else CarParams()
        self.random_start = random_start
        self.start_noise = start_noise
        if not runoff_m >= 0:
            raise ValueError(f"runoff_m must be >= 0 m, got {runoff_m!r}")
        self.runoff_m = float(runoff_m)
        # The dynamics' inputs for every (action, surface) pair: a step's are one lookup.
        table = action_table(self.device).to(torch.float64)
        self._control_inputs = dynamics.action_inputs(table, self.car_params)
        self.range_finders = RangeFinders(self.track)
        self.camera = Camera(self.track) if self.pixels else None
        n = batch[0]
        dev = self.device
        self._n = n
        steps = [round(m / self.track.spacing_m) for m in CURVATURE_LOOKAHEAD_M]
        self._lookahead_steps = torch.tensor(steps, device=dev)
        # Curvature (float32, as observed) by centre-line sample, continued past the end of the
        # lap by the longest look-ahead, so that sample + look-ahead needs no wrap-around.
        samples = self.track.centre.shape[0]
        wrapped = torch.arange(samples + max(steps), device=dev) % samples
        self._curvature = self.track.centre[wrapped, 4].to(torch.float32)
        self._closed = False
        self._generator = torch.Generator(device=dev)
        self._generator.manual_seed(int(torch.randint(0, 2**62, ()).item()))
        zeros = torch.zeros(n, dtype=torch.float64, device=dev)
        x, y, heading = self.track.pose_at(zeros, zeros)
        self._start_line = _StartLine(
            x, y, heading, torch.sin(heading), torch.cos(heading), self.track.index_at(zeros)
        )
        self._car = CarState.at_rest(zeros, zeros, zeros, zeros, self.car_params)
        self._index = torch.zeros(n, dtype=torch.long, device=dev)
        self._s = zeros.clone()
        self._progress = zeros.clone()
        self._elapsed = zeros.clone()
        self._steps = torch.zeros(n, dtype=torch.long, device=dev)
        self._on_road = torch.ones(n, dtype=torch.bool, device=dev)
        self._angle = zeros.clone()
        # The last observation returned, by flat key: a partial reset's other cars.
        self._last_obs: dict[NestedKey, torch.Tensor] | None = None
        # The new episodes of the cars a step finished, observed in that step's pass
        # (see :meth:`maybe_reset`); None once anything else touched the cars or the seed.
        self._pending: _PendingStarts | None = None
        # (s, track_pos, angle) of every car as last placed, (3, B): the track coordinates of
        # the cars just started.
        self._placed: torch.Tensor | None = None
        self.observation_spec = make_observation_spec(batch, pixels=self.pixels, device=dev)
        self._observation_keys = tuple(self.observation_spec.keys(True, True))
        self.action_spec = make_action_spec(batch, device=dev, actions=self.actions)
        self.reward_spec = make_reward_spec(batch, device=dev)
        self.done_spec = make_done_spec(batch, device=dev)

    @property
    def episode_generator(self) -> torch.Generator:
        """The generator episode starts are drawn from (a run's checkpoint keeps its state)."""
        return self._generator

    # EnvBase --------------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self._pending = None
        if seed is None:
            seed = int(torch.randint(0, 2**62, ()).item())
        self._generator.manual_seed(int(seed))

    def close(self, *, raise_if_closed: bool = True) -> None:
        self._closed = True
        super().close(raise_if_closed=raise_if_closed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        if self._closed:
            raise EnvClosedError(self)
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(self._n)
            if mask.all():
                mask = None  # the same draws and placement as a full reset
        self._start_episodes(mask)
        if mask is None:  # every car just placed: their coordinates as placed
            obs = self._last_obs = self._observe_cars(torch.arange(self._n, device=self.device))
            return self._tensordict(obs)
        if self._last_obs is None:
            return self._observe()
        # A partial reset observes only the new starts; TorchRL keeps the other cars' entries
        # (given here as last returned, for a reset input that does not carry them).
        ids = mask.nonzero().squeeze(-1)
        new = self._observe_cars(ids)
        obs = {key: self._last_obs[key].index_copy(0, ids, new[key]) for key in new}
        self._last_obs = obs
        return self._tensordict(obs)

    def maybe_reset(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Resets the cars that are done, as :meth:`EnvBase.maybe_reset`, for this env's own
        step output.

        The result is the same (pinned by a test): the reset cars get their first observation
        and done flags False, every other entry of theirs (e.g. the last action) is zeroed, the
        other cars keep theirs. But EnvBase observes all cars again and merges that into the
        input with ``torch.where`` over every entry, pixels included (most of a step's time at
        B=64); here only the reset cars' rows are written. Their new episodes were already
        drawn and observed by the step that finished them, in the same sensor pass as the
        other cars (a second pass for a few cars costs nearly as much as the first, in fixed
        per-operation cost); the draws advance the env's generator only here, so that the
        episodes are the same as those of a reset without the step's help.
        """
        done = tensordict.get("done", None)
        if done is None:
            return super().maybe_reset(tensordict)
        mask = done.reshape(self._n)
        if not mask.any():  # EnvBase's: nothing to reset, the input as it is
            return tensordict
        if not set(self._observation_keys) <= set(tensordict.keys(True, True)):
            return super().maybe_reset(tensordict)
        pending = self._pending
        if pending is not None and torch.equal(pending.mask, mask):
            self._commit_starts(pending)
            ids, new = pending.ids, pending.obs
        else:
            self._start_episodes(mask)
            ids = mask.nonzero().squeeze(-1)
            new = self._observe_cars(ids)
        obs = {}

        def merged(key: NestedKey, value: torch.Tensor) -> torch.Tensor:
            if key in new:
                value = obs[key] = value.index_copy(0, ids, new[key])
                return value
            return value.index_fill(0, ids, 0)  # done flags and the rest, zeroed as EnvBase does

        entries = _plain_entries(tensordict)
        if entries is None:
            for key in tensordict.keys(True, True):
                tensordict.set(key, merged(key, tensordict.get(key)))
        else:  # straight into the entries' dicts: TensorDict's get/set cost more than the copies
            for full_key, holder, key in entries:
                holder[key] = merged(full_key, holder[key])
        self._last_obs = obs
        return tensordict

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self._closed:
            raise EnvClosedError(self)
        action = step_action(tensordict)
        if self.actions == "continuous":
            steer, accel_brake = validate_controls(action, self.batch_size)
            inputs = dynamics.control_inputs(
                steer.to(torch.float64), accel_brake, self._on_road, self.car_params
            )
        else:
            inputs = self._discrete_inputs(action)
        self._car = dynamics.integrate(self._car, inputs, self.car_params, self.dt_s)
        s_before = self._s
        car, index, s, track_pos, angle = self._locate()
        length = self.track.length_m
        self._progress = self._progress + (
            torch.remainder(s - s_before + length / 2, length) - length / 2
        )
        self._elapsed = self._elapsed + self.dt_s
        self._steps = self._steps + 1
        terminated = self.rules.terminated(
            angle, car.speed_mps, self._elapsed, self._progress >= length
        )
        truncated = self.rules.truncated(self._steps)
        done = terminated | truncated
        on_road = self._on_road
        self._pending = None
        if done.any():
            # The finished cars' new episodes, observed with the others in one pass.
            pending = self._prepare_starts(done)
            both = self._sensors(
                car.cat(pending.car),
                torch.cat([index, pending.index]),
                torch.cat([s, pending.s]),
                torch.cat([track_pos, pending.track_pos]),
                torch.cat([angle, pending.angle]),
                torch.cat([on_road, pending.on_road]),
            )
            n = self._n
            obs = {key: value[:n] for key, value in both.items()}
            pending.obs.update((key, value[n:]) for key, value in both.items())
            self._pending = pending
        else:
            obs = self._sensors(car, index, s, track_pos, angle, on_road)
        self._last_obs = obs
        # Reward and every done flag at their specs' shapes and dtypes: what CompleteStepMixin
        # needs to skip EnvBase's completion pass (tests/envs/procedural pin the step's output
        # against the specs with check_env_specs).
        return self._tensordict(
            obs,
            reward=reward(car.speed_mps, angle, track_pos).to(torch.float32).unsqueeze(-1),
            terminated=terminated.unsqueeze(-1),
            truncated=truncated.unsqueeze(-1),
            done=done.unsqueeze(-1),
        )

    def _discrete_inputs(self, action: torch.Tensor) -> torch.Tensor:
        """The dynamics' inputs of the six actions: one lookup in the (action, surface) table."""
        # On CPU an index out of range fails the inputs' lookup (index_select checks its
        # indices), before anything changed: the range check then runs only for its error. On
        # CUDA the lookup would not fail cleanly, so the check runs first.
        on_cpu = self.device.type == "cpu"
        action = validate_action(action, self.batch_size, check_range=not on_cpu)
        try:
            return dynamics.select_inputs(self._control_inputs, action, self._on_road)
        except RuntimeError:
            validate_action(action, self.batch_size)  # raises the ValueError naming the value
            raise

    def _start_episodes(self, mask: torch.Tensor | None) -> None:
        """New episodes for the cars in ``mask`` (B,) bool (all when None), from the env's seed."""
        self._place(*self._draw_starts(), mask)

    def _draw_starts(self) -> tuple[torch.Tensor | None, ...]:
        """Start (distance, track_pos, angle, speed) of a new episode for every car; the
        distance is None for the start line (no random start)."""
        n, dev, g = self._n, self.device, self._generator
        draws = torch.rand(3, n, generator=g, device=dev, dtype=torch.float64)
        s = draws[0] * self.track.length_m if self.random_start else None
        noise = 1.0 if self.start_noise else 0.0
        track_pos = noise * 0.1 * (2 * draws[1] - 1)
        angle = noise * math.radians(3.0) * (2 * draws[2] - 1)
        return s, track_pos, angle, torch.zeros_like(track_pos)

    def _prepare_starts(self, mask: torch.Tensor) -> _PendingStarts:
        """What ``_start_episodes(mask)`` then ``_observe_cars`` would do, without doing it: the
        new cars and their track coordinates (their observation is added by the caller). The
        generator is left as it was; the state it would have after the draws is kept."""
        g = self._generator
        before = g.get_state()
        fresh, index, placed = self._fresh_cars(*self._draw_starts())
        after = g.get_state()
        g.set_state(before)
        ids = mask.nonzero().squeeze(-1)
        car = fresh.select(ids)
        located = self._start_coordinates(index.index_select(0, ids), placed, ids)
        return _PendingStarts(mask, ids, fresh, index, after, car, *located, obs={})

    def _commit_starts(self, pending: _PendingStarts) -> None:
        """Starts the episodes of ``pending`` as ``_start_episodes`` then ``_observe_cars``."""
        self._generator.set_state(pending.generator_state)
        self._commit_place(pending.fresh, pending.fresh_index, pending.mask)
        ids = pending.ids
        self._index = self._index.index_copy(0, ids, pending.index)
        self._s = self._s.index_copy(0, ids, pending.s)
        self._angle = self._angle.index_copy(0, ids, pending.angle)
        self._on_road = self._on_road.index_copy(0, ids, pending.on_road)

    # Placing cars (tests, probes, data generation) -----------------------------------------------
    def place_cars(
        self,
        distance_m: torch.Tensor | float,
        track_pos: torch.Tensor | float = 0.0,
        angle: torch.Tensor | float = 0.0,
        speed_mps: torch.Tensor | float = 0.0,
        mask: torch.Tensor | None = None,
    ) -> TensorDictBase:
        """Put cars at (distance along the track, d_c, alpha) rolling at ``speed_mps``.

        Starts a new episode for the placed cars (``mask`` (B,) bool selects them; all by
        default) and returns the observation, like ``reset``.
        """

        def as_tensor(value) -> torch.Tensor:
            t = torch.as_tensor(value, dtype=torch.float64, device=self.device)
            return t.expand(self._n).clone()

        self._place(
            as_tensor(distance_m),
            as_tensor(track_pos),
            as_tensor(angle),
            as_tensor(speed_mps),
            mask,
        )
        return self._observe()

    def _place(self, s, track_pos, angle, speed, mask) -> None:
        fresh, index, self._placed = self._fresh_cars(s, track_pos, angle, speed)
        self._commit_place(fresh, index, mask)

    def _fresh_cars(self, s, track_pos, angle, speed) -> tuple[CarState, torch.Tensor, ...]:
        """Every car placed at (s, track_pos, angle, speed), its nearest centre sample, and its
        (s, track_pos, angle) as placed, (3, B) (the track coordinates of a car just placed).
        ``s`` None: on the start line."""
        d = track_pos * self.track.half_width_m
        if s is None:
            # The start line's pose, kept: what pose_at(0, d) computes, to the bit, in a tenth
            # of the tensor operations (most episodes start here, several a step at B=64).
            line = self._start_line
            s = torch.zeros_like(track_pos)
            x, y = line.x - d * line.sin, line.y + d * line.cos
            track_heading, index = line.heading, line.index
        else:
            s = torch.remainder(s, self.track.length_m)
            x, y, track_heading = self.track.pose_at(s, d)
            index = self.track.index_at(s)
        fresh = CarState.at_rest(x, y, track_heading + angle, speed, self.car_params)
        placed = torch.stack(torch.broadcast_tensors(s, track_pos, angle))
        return fresh, index, placed

    def _commit_place(self, fresh: CarState, index: torch.Tensor, mask) -> None:
        self._pending = None
        zeros = torch.zeros_like(fresh.x)
        if mask is None:
            self._car, self._index = fresh, index
            self._progress, self._elapsed = zeros, zeros.clone()
            self._steps = torch.zeros_like(self._steps)
        else:
            mask = mask.to(self.device).reshape(self._n)
            self._car = self._car.where(mask, fresh)
            self._index = torch.where(mask, index, self._index)
            self._progress = torch.where(mask, zeros, self._progress)
            self._elapsed = torch.where(mask, zeros, self._elapsed)
            self._steps = torch.where(mask, 0, self._steps)

    # Observation ----------------------------------------------------------------------------------
    def _observe(self) -> TensorDictBase:
        """Every car's observation as the env's output."""
        car, index, s, track_pos, angle = self._locate()
        obs = self._last_obs = self._sensors(car, index, s, track_pos, angle, self._on_road)
        return self._tensordict(obs)

    def _locate(self) -> tuple[torch.Tensor | CarState, ...]:
        """Every car's track coordinates (car, index, s, track_pos, angle), kept as the env's,
        after stopping the cars that went into the barrier."""
        car, track = self._car, self.track
        index, s, d, track_heading = track.project(car.x, car.y, self._index)
        s = torch.remainder(s, track.length_m)
        barrier_m = track.half_width_m + self.runoff_m
        crashed = d.abs() > barrier_m
        if crashed.any():  # into the barrier: stopped on its line, heading kept
            # Back along the track's normal (-sin, cos) at the car's own track coordinates,
            # by the depth it went past the barrier: the point (s, +-barrier).
            clamped = d.clamp(-barrier_m, barrier_m)
            back = d - clamped
            x = torch.addcmul(car.x, back, torch.sin(track_heading))
            y = torch.addcmul(car.y, back, torch.cos(track_heading), value=-1.0)
            d = clamped
            stopped = CarState.at_rest(x, y, car.heading, torch.zeros_like(x), self.car_params)
            car = self._car = car.where(crashed, stopped)
        track_pos = d / track.half_width_m
        angle = torch.remainder(car.heading - track_heading + math.pi, 2 * math.pi) - math.pi
        self._index, self._s, self._angle = index, s, angle
        self._on_road = track_pos.abs() <= 1.0
        return car, index, s, track_pos, angle

    @staticmethod
    def _start_coordinates(
        index: torch.Tensor, placed: torch.Tensor, ids: torch.Tensor
    ) -> tuple[torch.Tensor, ...]:
        """(index, s, track_pos, angle, on_road) of the cars ``ids`` just placed (``placed``
        from :meth:`_fresh_cars`, ``index`` theirs): the coordinates they were placed at, which
        projecting their pose back onto the track gives to rounding (pinned by a test)."""
        s, track_pos, angle = placed.index_select(1, ids).unbind(0)
        angle = torch.remainder(angle + math.pi, 2 * math.pi) - math.pi
        return index, s, track_pos, angle, track_pos.abs() <= 1.0

    def _observe_cars(self, ids: torch.Tensor) -> dict[NestedKey, torch.Tensor]:
        """The observation of the cars ``ids`` only, just started by :meth:`_start_episodes`,
        updating their track coordinates."""
        car = self._car.select(ids)
        located = self._start_coordinates(self._index.index_select(0, ids), self._placed, ids)
        index, s, track_pos, angle, on_road = located
        self._index = self._index.index_copy(0, ids, index)
        self._s = self._s.index_copy(0, ids, s)
        self._angle = self._angle.index_copy(0, ids, angle)
        self._on_road = self._on_road.index_copy(0, ids, on_road)
        return self._sensors(car, index, s, track_pos, angle, on_road)

    def _sensors(self, car, index, s, track_pos, angle, on_road) -> dict[NestedKey, torch.Tensor]:
        """Observation entries (flat keys) of the cars in ``car`` from their track coordinates."""
        f32 = torch.float32
        # The (B, 1) ground-truth entries, converted to float32 in one go.
        truth = torch.stack([track_pos, angle, car.speed_mps, s]).to(f32).unsqueeze(-1)
        track_pos_t, angle_t, speed_t, distance_t = truth.unbind(0)
        obs = {
            TRACK_KEY: self.range_finders(car.x, car.y, car.heading, index, on_road).to(f32),
            CAR_KEY: torch.cat([car.speed_mps.unsqueeze(-1), car.wheel_spin_radps], -1).to(f32),
            TRACK_POS_KEY: track_pos_t,
            ANGLE_KEY: angle_t,
            SPEED_KEY: speed_t,
            DISTANCE_KEY: distance_t,
            CURVATURE_KEY: self._curvature[index.unsqueeze(-1) + self._lookahead_steps],
        }
        if self.camera is not None:
            obs[PIXELS_KEY] = self.camera.render(car.x, car.y, car.heading, index)
        return obs

    def _tensordict(self, obs: dict[NestedKey, torch.Tensor], **extra) -> TensorDict:
        # _new_unsafe: the entries are the specs' keys, shapes and dtypes on the env's device by
        # construction, so the public constructor's per-entry checks are skipped.
        batch, device = self.batch_size, self.device
        state = {key[1]: value for key, value in obs.items() if isinstance(key, tuple)}
        out = {key: value for key, value in obs.items() if not isinstance(key, tuple)}
        out[STATE_KEY] = TensorDict._new_unsafe(state, batch_size=batch, device=device)
        out.update(extra)
        return TensorDict._new_unsafe(out, batch_size=batch, device=device)


class _StartLine(NamedTuple):
    """The start line's centre pose for every car, (B,) each: x, y, track heading, its sine
    and cosine, nearest centre sample."""

    x: torch.Tensor
    y: torch.Tensor
    heading: torch.Tensor
    sin: torch.Tensor
    cos: torch.Tensor
    index: torch.Tensor


class _PendingStarts(NamedTuple):
    """New episodes for the cars in ``mask`` (ids ``ids``), prepared by the step that finished
    them: every car's fresh state and centre sample (what ``_place`` merges in), the
    generator's state after the draws, the new cars' state, track coordinates and, filled in
    by the step, observation."""

    mask: torch.Tensor
    ids: torch.Tensor
    fresh: CarState
    fresh_index: torch.Tensor
    generator_state: torch.Tensor
    car: CarState
    index: torch.Tensor
    s: torch.Tensor
    track_pos: torch.Tensor
    angle: torch.Tensor
    on_road: torch.Tensor
    obs: dict[NestedKey, torch.Tensor]


def _plain_entries(tensordict: TensorDictBase) -> list | None:
    """(nested key, the dict that holds it, its key there) of every tensor of a plain
    TensorDict whose nested entries are plain TensorDicts of tensors one level down (a step_mdp
    output's nested tensordicts are its own), or None for any other structure."""
    if type(tensordict) is not TensorDict:
        return None
    entries = []
    root = tensordict._tensordict
    for key, value in root.items():
        if type(value) is torch.Tensor:
            entries.append((key, root, key))
        elif type(value) is TensorDict:
            holder = value._tensordict
            for sub_key, sub_value in holder.items():
                if type(sub_value) is not torch.Tensor:
                    return None
                entries.append(((key, sub_key), holder, sub_key))
        else:
            return None
    return entries


def _batch_size(batch_size: int | Sequence[int]) -> torch.Size:
    if isinstance(batch_size, int) and not isinstance(batch_size, bool):
        batch_size = (batch_size,)
    try:
        batch = torch.Size(batch_size)
    except TypeError:
        batch = None
    if batch is None or len(batch) != 1 or batch[0] < 1:
        raise ValueError(f"batch_size must be a positive int B or (B,), got {batch_size!r}")
    return batch
