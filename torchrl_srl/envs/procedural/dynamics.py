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
    p = params
    substeps = max(1, math.ceil(duration_s / p.max_substep_s - 1e-9))
    dt_s = duration_s / substeps
    x, y, heading, v, r = state.x, state.y, state.heading, state.speed_mps, state.yaw_rate
    dtype = x.dtype
    accel_brake = accel_brake.to(dtype)
    throttle = accel_brake.clamp(min=0.0)
    brake = accel_brake.clamp(max=0.0).neg_()
    # Everything set by the surface (road or not) in one lookup: the rear tyres' drive limit
    # and all four's brake limit (N), off-road resistance, the grip (m/s^2) squared, and the
    # 30% of it always left for cornering, squared.
    surface = _surface_table(p, dtype, x.device).index_select(1, on_road.long())
    drive_grip_n, brake_grip_n, off_road_coef, grip_sq, min_lateral_sq = surface.unbind()
    # Everything that does not depend on the speed is hoisted out of the substep loop.
    brake_request_n = brake * p.max_brake_force_n
    inv_mass = 1.0 / p.mass_kg
    fixed_accel = torch.minimum(brake_request_n, brake_grip_n).add_(p.rolling_resistance_n)
    fixed_accel.mul_(-inv_mass)
    kinematic_gain = torch.tan(steer.to(dtype) * p.max_steer_rad).mul_(1.0 / p.wheelbase_m)
    yaw_gain = dt_s / p.yaw_time_constant_s
    ones = torch.ones_like(v)
    inv_us_sq = 1.0 / p.understeer_speed_mps**2
    for _ in range(substeps):
        v_safe = v.clamp(min=1.0)
        drive_request_n = v_safe.reciprocal().mul_(p.power_w).clamp_(max=p.max_drive_force_n)
        drive_request_n.mul_(throttle)
        resist_n = (v * p.drag_n_per_mps2).add_(off_road_coef).mul_(v)
        accel = torch.minimum(drive_request_n, drive_grip_n).sub_(resist_n)
        accel = torch.add(fixed_accel, accel, alpha=inv_mass)
        # Friction circle: what the longitudinal force leaves for cornering.
        lateral_grip = torch.addcmul(grip_sq, accel, accel, value=-1.0)
        lateral_grip = torch.maximum(lateral_grip, min_lateral_sq).sqrt_()
        yaw_request = (v * kinematic_gain).div_(torch.addcmul(ones, v, v, value=inv_us_sq))
        yaw_limit = lateral_grip.div_(v_safe)
        yaw_target = torch.clamp(yaw_request, min=-yaw_limit, max=yaw_limit)
        r = torch.lerp(r, yaw_target, yaw_gain)
        # Sliding (asking more than the tyres give) scrubs speed.
        scrub = yaw_request.abs_().sub_(yaw_limit).mul_(v).mul_(0.1).clamp_(0.0, 3.0)
        v = torch.add(v, accel.sub_(scrub), alpha=dt_s).clamp_(min=0.0)
        heading = torch.add(heading, r, alpha=dt_s)
        step_m = v * dt_s
        x = torch.addcmul(x, step_m, torch.cos(heading))
        y = torch.addcmul(y, step_m, torch.sin(heading))
    heading = torch.remainder(heading + math.pi, 2 * math.pi) - math.pi
    wheels = _wheel_spin(
        state.wheel_spin_radps,
        v,
        r,
        throttle,
        drive_request_n,
        drive_grip_n,
        brake_request_n,
        brake_grip_n,
        p,
        dt_s * substeps,
    )
    return CarState(x, y, heading, v, r, wheels)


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
    spin,
    v,
    r,
    throttle,
    drive_request_n,
    drive_grip_n,
    brake_request_n,
    brake_grip_n,
    p: CarParams,
    duration_s: float,
) -> torch.Tensor:
    """Wheel rotational speeds after ``duration_s``, relaxing towards their slip-adjusted targets."""
    # Ground speed under the right and left wheels (the outside of a left turn is the right
    # side), FR FL RR RL, plus the slip: rear spin-up under throttle, lock-up under braking.
    half_track = (0.5 * p.track_width_m) * r
    spin_up = torch.clamp(drive_request_n / drive_grip_n - 1.0, 0.0, 1.0).mul_(15.0)
    spin_up = torch.addcmul(spin_up, v, throttle, value=0.05)
    lock = torch.clamp(brake_request_n / brake_grip_n - 0.7, 0.0, 0.3).mul_(-1.0 / 0.3)
    locked_v = torch.addcmul(v, lock, v)
    right, left = locked_v + half_track, locked_v - half_track
    target = torch.stack([right, left, right + spin_up, left + spin_up], -1)
    target = target.clamp_(min=0.0).mul_(1.0 / p.wheel_radius_m)
    return torch.lerp(target, spin, math.exp(-duration_s / p.wheel_time_constant_s))
