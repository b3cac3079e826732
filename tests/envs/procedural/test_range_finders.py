"""Range finders against closed-form answers on a straight and in a constant-radius curve."""

import math

import pytest
import torch

from torchrl_srl.envs.constants import TRACK_OFF_VALUE, TRACK_SENSOR_ANGLES_DEG
from torchrl_srl.envs.procedural import ProceduralRacingEnv

ANGLES = [math.radians(a) for a in TRACK_SENSOR_ANGLES_DEG]


def _stadium_geometry(stadium):
    """The conftest stadium's straight length, curve radius and half width (m), read from the
    layout itself (importing conftest by name breaks when pytest collects other test folders
    with a conftest of their own in the same run)."""
    straight, curve = stadium.segments[0], stadium.segments[1]
    assert straight.curvature == 0.0 and curve.curvature > 0.0
    return straight.length_m, 1.0 / curve.curvature, stadium.width_m / 2


def _readings(layout, distance_m, track_pos, angle=0.0):
    env = ProceduralRacingEnv(layout, batch_size=1, pixels=False)
    obs = env.place_cars(distance_m, track_pos=track_pos, angle=angle)
    return obs["track"][0].double(), obs


def _ray_circle(px, py, ux, uy, radius):
    """Smallest positive t with |p + t u| = radius (circle at the origin), or inf."""
    b = px * ux + py * uy
    disc = b * b - (px * px + py * py - radius * radius)
    if disc < 0:
        return math.inf
    roots = [t for t in (-b - math.sqrt(disc), -b + math.sqrt(disc)) if t > 1e-9]
    return min(roots, default=math.inf)


@pytest.mark.parametrize("track_pos", [0.0, 0.5, -0.3])
def test_range_finders_are_exact_on_a_straight(stadium, track_pos):
    straight_m, radius_m, hw = _stadium_geometry(stadium)
    # 100 m before the first curve; the car points along the track axis.
    x0 = straight_m - 100.0
    d0 = track_pos * hw
    readings, _ = _readings(stadium, x0, track_pos)
    for angle, reading in zip(ANGLES, readings.tolist(), strict=True):
        if angle > 1e-9:  # left edge of the straight
            expected = (hw - d0) / math.sin(angle)
        elif angle < -1e-9:  # right edge
            expected = (hw + d0) / math.sin(-angle)
        else:
            # Straight ahead: along the straight into the left-hand curve (centre at
            # (straight_m, radius_m)), out through its outer edge of radius R + hw.
            expected = straight_m + math.sqrt((radius_m + hw) ** 2 - (d0 - radius_m) ** 2) - x0
        if expected > 200.0:
            expected = 200.0
        # Beams that would leave the straight section are left to the curve test.
        if abs(angle) < 1e-9 or (x0 + expected * math.cos(angle) < straight_m):
            assert reading == pytest.approx(expected, rel=1e-5, abs=1e-4), angle


@pytest.mark.parametrize("track_pos", [0.0, 0.4, -0.6])
def test_range_finders_are_exact_in_a_constant_radius_curve(stadium, track_pos):
    straight_m, radius_m, hw = _stadium_geometry(stadium)
    # Halfway round the first semicircle; place the circle's centre at the origin.
    s = straight_m + math.pi * radius_m / 2
    readings, obs = _readings(stadium, s, track_pos)
    rho = radius_m - track_pos * hw  # left turn: positive d_c is towards the centre
    # Car at (0, -rho) relative to the centre, heading +x (counter-clockwise tangent).
    px, py = 0.0, -rho
    assert obs["state", "curvature_ahead"][0, 0].item() == pytest.approx(1 / radius_m)
    for angle, reading in zip(ANGLES, readings.tolist(), strict=True):
        ux, uy = math.cos(angle), math.sin(angle)
        hits = [
            _ray_circle(px, py, ux, uy, radius_m - hw),
            _ray_circle(px, py, ux, uy, radius_m + hw),
        ]
        expected = min(min(hits), 200.0)
        hit_y = py + expected * uy
        # The semicircle spans +-90 degrees of arc around the car: hits stay in it (y <= 0).
        assert hit_y <= 1e-9
        assert reading == pytest.approx(expected, rel=1e-5, abs=1e-4), angle


def test_range_finders_read_minus_one_everywhere_off_the_track(stadium):
    readings, obs = _readings(stadium, 100.0, track_pos=1.2)
    assert obs["state", "track_pos"].item() == pytest.approx(1.2, abs=1e-5)
    assert torch.all(readings == TRACK_OFF_VALUE)
    readings, _ = _readings(stadium, 100.0, track_pos=0.99)
    assert torch.all(readings > 0)


def test_range_finders_cap_at_200_m(stadium):
    readings, _ = _readings(stadium, 10.0, track_pos=0.0)
    # Straight ahead on a 400 m straight: nothing within range.
    assert readings[TRACK_SENSOR_ANGLES_DEG.index(0.0)].item() == pytest.approx(200.0)


@pytest.mark.parametrize(("track_pos", "angle"), [(0.0, 0.0), (0.5, 0.3), (-0.7, -0.5)])
def test_range_finders_are_exact_on_a_track_of_arcs_only(ring, track_pos, angle):
    # A circle (no straight piece at all): every beam, in every direction, hits an arc edge.
    radius_m = 1.0 / ring.segments[0].curvature
    hw = ring.width_m / 2
    readings, _ = _readings(ring, 100.0, track_pos, angle=angle)
    rho = radius_m - track_pos * hw  # left turn: positive d_c is towards the centre
    for beam, reading in zip(ANGLES, readings.tolist(), strict=True):
        # Car at (0, -rho) from the centre, heading +x turned by the car's angle.
        ux, uy = math.cos(beam + angle), math.sin(beam + angle)
        hits = [
            _ray_circle(0.0, -rho, ux, uy, radius_m - hw),
            _ray_circle(0.0, -rho, ux, uy, radius_m + hw),
        ]
        assert reading == pytest.approx(min(min(hits), 200.0), rel=1e-5, abs=1e-4), beam
