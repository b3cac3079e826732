"""Car dynamics: a bicycle model with understeer, grip limits, engine and brakes, batched over cars.

The model (all per car; an env step's duration is integrated in equal explicit Euler substeps of
at most ``CarParams.max_substep_s``, 0.05 s: the model has no dynamics faster than its 0.08 s yaw
lag, and the wheels relax analytically, so finer substeps only cost time):

- Longitudinal: the throttle gives a drive force limited by the engine (``max_drive_force_n``, and
  ``power_w / v`` at speed) and by the rear tyres' grip; the brakes a force limited by the grip of
  all four tyres; aerodynamic drag ``drag_n_per_mps2 * v^2``, rolling resistance, and off the road
  an extra resistance proportional to speed (grass/gravel), so the car is much slower there. There
  is no reverse: brakes and resistance stop the car at v = 0.
- Lateral: the kinematic bicycle yaw rate ``v tan(delta) / L`` reduced by the understeer factor
  ``1 / (1 + (v / understeer_speed_mps)^2)`` and capped where the lateral acceleration ``v r``
  would exceed the grip left over by the longitudinal force (friction circle). The yaw rate follows
  that target with a first-order lag; when the driver asks for more than the tyres give, the car
  runs wide and scrubs speed. Grip is ``grip_road`` on the road and ``grip_off_road`` beyond it.
- Wheels: each wheel's rotational speed follows its ground speed (v plus or minus the yaw rate
  times half the track width), the rear (driven) wheels spin up under throttle, more so when the
  requested drive force exceeds their grip, and wheels lock under braking harder than the grip.

Deterministic: no noise anywhere; the env's seed only draws start states.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import torch

GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class CarParams:
    """Physical parameters (roughly TORCS's car1-trb1: 1150 kg, 21 degree steer lock)."""

    mass_kg: float = 1150.0
    wheelbase_m: float = 2.6
    track_width_m: float = 1.6
    wheel_radius_m: float = 0.33
    max_steer_rad: float = 0.366
    power_w: float = 220e3
    max_drive_force_n: float = 9e3
    max_brake_force_n: float = 16e3
    drag_n_per_mps2: float = 0.38
    rolling_resistance_n: float = 150.0
    off_road_resistance_n_per_mps: float = 150.0
    grip_road: float = 1.4
    grip_off_road: float = 0.6
    rear_weight_fraction: float = 0.55
    understeer_speed_mps: float = 25.0
    yaw_time_constant_s: float = 0.08
    wheel_time_constant_s: float = 0.05
    max_substep_s: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ValueError(f"CarParams.{f.name} must be a positive number, got {value!r}")
        if self.rear_weight_fraction >= 1:
            raise ValueError(
                f"CarParams.rear_weight_fraction must be in (0, 1), got {self.rear_weight_fraction}"
            )


@dataclass
class CarState:
    """Per-car state, each a float64 tensor of shape (B,) (``wheel_spin_radps``: (B, 4))."""

    x: torch.Tensor
    y: torch.Tensor
    heading: torch.Tensor
    speed_mps: torch.Tensor
    yaw_rate: torch.Tensor
    wheel_spin_radps: torch.Tensor  # FR, FL, RR, RL

    def where(self, mask: torch.Tensor, other: CarState) -> CarState:
        """``other`` where ``mask`` (B,) is True, self elsewhere."""
        return CarState(
            *(
                torch.where(mask.view(-1, *([1] * (a.dim() - 1))), b, a)
                for a, b in zip(self.tensors(), other.tensors(), strict=True)
            )
        )

    def cat(self, other: CarState) -> CarState:
        """The cars of ``self`` followed by those of ``other``."""
        return CarState(
            *(torch.cat([a, b]) for a, b in zip(self.tensors(), other.tensors(), strict=True))
        )

    def select(self, ids: torch.Tensor) -> CarState:
        """The cars ``ids`` (int64 indices)."""
        return CarState(*(t.index_select(0, ids) for t in self.tensors()))

    def tensors(self) -> tuple[torch.Tensor, ...]:
        return (self.x, self.y, self.heading, self.speed_mps, self.yaw_rate, self.wheel_spin_radps)

    @staticmethod
    def at_rest(x, y, heading, speed_mps, params: CarParams) -> CarState:
        """Cars at a pose, rolling straight at ``speed_mps`` with free-rolling wheels."""
        spin = (speed_mps / params.wheel_radius_m).unsqueeze(-1).expand(-1, 4).clone()
        return CarState(x, y, heading, speed_mps, torch.zeros_like(x), spin)


#: Rows of a control-inputs table (see :func:`control_inputs`): everything an env step's
#: integration needs from the driver's controls and the surface, per car.
CONTROL_INPUTS = (
    "throttle",  # [0, 1]
    "kinematic_gain",  # tan(steering angle) / wheelbase, 1/m
    "fixed_accel",  # brake and rolling resistance, m/s^2 (<= 0)
    "drive_grip_n",  # the rear tyres' drive limit, N
    "inv_drive_grip",  # its inverse, 1/N
    "off_road_coef",  # off-road resistance, N per m/s
    "grip_sq",  # grip, (m/s^2)^2
    "min_lateral_sq",  # the 30% of it always left for cornering, squared
    "lock",  # wheel lock-up under braking, in [-1, 0]
)


def control_inputs(
    steer: torch.Tensor, accel_brake: torch.Tensor, on_road: torch.Tensor, params: CarParams
) -> torch.Tensor:
    """Per-car inputs of :func:`integrate` from the controls and the surface, (len(CONTROL_INPUTS),
    B) in the dtype of ``steer`` (float64 for the cars' state).

    ``steer`` in [-1, 1] (positive left), ``accel_brake`` in [-1, 1] (positive throttle, negative
    brake), ``on_road`` bool (B,): the surface under each car. None of it depends on the speed,
    so a table of every (action, surface) pair (:func:`action_inputs`) serves a whole run.
    """
    p = params
    dtype = steer.dtype
    accel_brake = accel_brake.to(dtype)
    throttle = accel_brake.clamp(min=0.0)
    brake_request_n = accel_brake.clamp(max=0.0).mul_(-p.max_brake_force_n)
    surface = _surface_table(p, dtype, steer.device).index_select(1, on_road.long())
    drive_grip_n, brake_grip_n, off_road_coef, grip_sq, min_lateral_sq = surface.unbind()
    fixed_accel = torch.minimum(brake_request_n, brake_grip_n).add_(p.rolling_resistance_n)
    fixed_accel.mul_(-1.0 / p.mass_kg)
    kinematic_gain = torch.tan(steer * p.max_steer_rad).mul_(1.0 / p.wheelbase_m)
    lock = torch.clamp(brake_request_n / brake_grip_n - 0.7, 0.0, 0.3).mul_(-1.0 / 0.3)
    rows = {
        "throttle": throttle,
        "kinematic_gain": kinematic_gain,
        "fixed_accel": fixed_accel,
        "drive_grip_n": drive_grip_n,
        "inv_drive_grip": drive_grip_n.reciprocal(),
        "off_road_coef": off_road_coef,
        "grip_sq": grip_sq,
        "min_lateral_sq": min_lateral_sq,
        "lock": lock,
    }
    return torch.stack([rows[name] for name in CONTROL_INPUTS])


def action_inputs(action_table: torch.Tensor, params: CarParams) -> torch.Tensor:
    """:func:`control_inputs` of every (action, surface) pair, (len(CONTROL_INPUTS), 2 A):
    column ``2 a + on_road`` for action ``a`` of ``action_table`` (A, 2) (steer, accel/brake),
    so that a step's inputs are one lookup (:func:`select_inputs`)."""
    steer, accel_brake = action_table.repeat_interleave(2, dim=0).unbind(1)
    on_road = torch.arange(2 * action_table.shape[0], device=action_table.device) % 2 == 1
    return control_inputs(steer, accel_brake, on_road, params)


def select_inputs(table: torch.Tensor, action: torch.Tensor, on_road: torch.Tensor) -> torch.Tensor:
    """The cars' inputs from an :func:`action_inputs` table: int64 ``action`` and bool
    ``on_road``, (B,) each."""
    return table.index_select(1, torch.add(on_road, action, alpha=2))


def step(
    state: CarState,
    steer: torch.Tensor,
    accel_brake: torch.Tensor,
    on_road: torch.Tensor,
    params: CarParams,
    duration_s: float,
) -> CarState:
    """Advance all cars by ``duration_s`` with constant controls.

    ``steer`` in [-1, 1] (positive left), ``accel_brake`` in [-1, 1] (positive throttle, negative
    brake), ``on_road`` bool (B,): the surface under each car, held for the whole step.
    """
    inputs = control_inputs(steer.to(state.x.dtype), accel_brake, on_road, params)
    return integrate(state, inputs, params, duration_s)


def integrate(
    state: CarState, inputs: torch.Tensor, params: CarParams, duration_s: float
) -> CarState:
    """Advance all cars by ``duration_s`` with the constant per-car ``inputs`` of
    :func:`control_inputs` (or :func:`select_inputs`)."""
    p = params
    substeps = max(1, math.ceil(duration_s / p.max_substep_s - 1e-9))
    dt_s = duration_s / substeps
    x, y, heading, v, r = state.x, state.y, state.heading, state.speed_mps, state.yaw_rate
    i = dict(zip(CONTROL_INPUTS, inputs.unbind(0), strict=True))  # by name, not by position
    throttle, kinematic_gain, fixed_accel = i["throttle"], i["kinematic_gain"], i["fixed_accel"]
    drive_grip_n, inv_drive_grip = i["drive_grip_n"], i["inv_drive_grip"]
    off_road_coef, grip_sq, min_lateral_sq = i["off_road_coef"], i["grip_sq"], i["min_lateral_sq"]
    lock = i["lock"]
    consts = _constants(p, x.dtype, x.device)  # 0-dim tensors: one op where a scalar needs two
    yaw_gain = dt_s / p.yaw_time_constant_s
    inv_mass = 1.0 / p.mass_kg
    for _ in range(substeps):
        v_safe = v.clamp(min=1.0)
        drive_request_n = torch.div(consts["power_w"], v_safe).clamp_(max=p.max_drive_force_n)
        drive_request_n.mul_(throttle)
        resist_n = torch.add(off_road_coef, v, alpha=p.drag_n_per_mps2).mul_(v)
        accel = torch.minimum(drive_request_n, drive_grip_n).sub_(resist_n)
        accel = torch.add(fixed_accel, accel, alpha=inv_mass)
        # Friction circle: what the longitudinal force leaves for cornering.
        lateral_grip = torch.addcmul(grip_sq, accel, accel, value=-1.0)
        lateral_grip = lateral_grip.clamp_(min=min_lateral_sq).sqrt_()
        yaw_request = (v * kinematic_gain).div_(
            torch.addcmul(consts["one"], v, v, value=1.0 / p.understeer_speed_mps**2)
        )
        yaw_limit = lateral_grip.div_(v_safe)
        request = yaw_request.abs()
        yaw_target = torch.minimum(request, yaw_limit).copysign_(yaw_request)
        r = torch.lerp(r, yaw_target, yaw_gain)
        # Sliding (asking more than the tyres give) scrubs speed: 0.1 v (|request| - limit),
        # up to 3 m/s^2.
        scrub = request.sub_(yaw_limit).mul_(v).clamp_(0.0, 30.0)
        v = torch.add(v, accel.sub_(scrub, alpha=0.1), alpha=dt_s).clamp_(min=0.0)
        heading = torch.add(heading, r, alpha=dt_s)
        step_m = v * dt_s
        x = torch.addcmul(x, step_m, torch.cos(heading))
        y = torch.addcmul(y, step_m, torch.sin(heading))
    heading = torch.remainder(heading + math.pi, 2 * math.pi).sub_(math.pi)
    wheels = _wheel_spin(
        state.wheel_spin_radps,
        v,
        r,
        throttle,
        drive_request_n,
        inv_drive_grip,
        lock,
        consts,
        p,
        dt_s * substeps,
    )
    return CarState(x, y, heading, v, r, wheels)


@functools.lru_cache(maxsize=16)
def _constants(p: CarParams, dtype: torch.dtype, device: torch.device) -> dict[str, torch.Tensor]:
    def scalar(value: float) -> torch.Tensor:
        return torch.tensor(value, dtype=dtype, device=device)

    return {
        "power_w": scalar(p.power_w),
        "one": scalar(1.0),
        "minus_one": scalar(-1.0),
        "sides": torch.tensor([1.0, -1.0, 1.0, -1.0], dtype=dtype, device=device),  # FR FL RR RL
        "rear": torch.tensor([0.0, 0.0, 1.0, 1.0], dtype=dtype, device=device),
    }


@functools.lru_cache(maxsize=16)
def _surface_table(p: CarParams, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """(5, 2) per-surface constants, column 0 off the road, 1 on it (see :func:`step`)."""
    columns = []
    for grip, off_road_coef in (
        (p.grip_off_road, p.off_road_resistance_n_per_mps),
        (p.grip_road, 0.0),
    ):
        grip_accel = grip * GRAVITY_MPS2
        columns.append(
            [
                grip_accel * p.mass_kg * p.rear_weight_fraction,
                grip_accel * p.mass_kg,
                off_road_coef,
                grip_accel * grip_accel,
                0.09 * grip_accel * grip_accel,
            ]
        )
    return torch.tensor(columns, dtype=dtype, device=device).t().contiguous()


def _wheel_spin(
    spin, v, r, throttle, drive_request_n, inv_drive_grip, lock, consts, p: CarParams, duration_s
) -> torch.Tensor:
    """Wheel rotational speeds after ``duration_s``, relaxing towards their slip-adjusted targets."""
    # Ground speed under the right and left wheels (the outside of a left turn is the right
    # side), FR FL RR RL, plus the slip: rear spin-up under throttle (more when the drive
    # request exceeds the rear tyres' grip), lock-up under braking.
    half_track = (0.5 * p.track_width_m) * r
    spin_up = torch.addcmul(consts["minus_one"], drive_request_n, inv_drive_grip)
    spin_up = spin_up.clamp_(0.0, 1.0).mul_(15.0).addcmul_(v, throttle, value=0.05)
    locked_v = torch.addcmul(v, lock, v)
    # (B, 4): v +- half the track (right: +, left: -), then + the spin-up on the rear wheels.
    target = torch.addcmul(locked_v.unsqueeze(-1), half_track.unsqueeze(-1), consts["sides"])
    target = target.addcmul_(spin_up.unsqueeze(-1), consts["rear"])
    target = target.clamp_(min=0.0).mul_(1.0 / p.wheel_radius_m)
    return torch.lerp(target, spin, math.exp(-duration_s / p.wheel_time_constant_s))
