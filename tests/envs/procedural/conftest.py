import math

import pytest

from torchrl_srl.envs.procedural import Segment, TrackLayout

STRAIGHT_M = 400.0
RADIUS_M = 100.0
WIDTH_M = 12.0


@pytest.fixture(scope="session")
def stadium() -> TrackLayout:
    """Two 400 m straights joined by two left-hand semicircles of radius 100 m, 12 m wide."""
    half_circle = Segment(math.pi * RADIUS_M, 1.0 / RADIUS_M)
    return TrackLayout(
        "stadium", (Segment(STRAIGHT_M), half_circle, Segment(STRAIGHT_M), half_circle), WIDTH_M
    )


@pytest.fixture(scope="session")
def ring() -> TrackLayout:
    """A circle of radius 50 m (314 m lap), for laps that finish quickly."""
    return TrackLayout("ring", (Segment(2 * math.pi * 50.0, 1 / 50.0),), 12.0)
