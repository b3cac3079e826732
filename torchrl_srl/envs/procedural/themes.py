"""Visual themes: what a track looks like from the driver's seat.

The paper's point is that a pixel policy can latch on to track-specific features ("the tree in the
background, the colour of the road markings") that do not carry over to another circuit. Each named
track therefore gets a theme that differs clearly from the others in every visual channel: sky,
skyline silhouette, a fixed landmark on the horizon, road and marking colours, marking style, kerbs,
verge, and the objects standing along the road. :func:`random_theme` makes more from a seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RGB = tuple[int, int, int]

SKYLINES = ("mountains", "city", "forest", "hills", "dunes")
CENTRE_STYLES = ("none", "dashed", "solid")


@dataclass(frozen=True)
class RoadsideObjects:
    """Upright objects repeated along the track (trees, poles, billboards, cones, ...).

    Each object is a box of ``width_m`` x ``height_m`` standing ``offset_m`` beyond the kerb, every
    ``spacing_m`` metres (with seeded jitter) on the given ``sides``; its lower ``split`` fraction
    has ``lower`` colour (a trunk, a post) and the rest ``upper`` (a crown, a panel).
    """

    height_m: float
    width_m: float
    lower: RGB
    upper: RGB
    split: float
    spacing_m: float
    offset_m: float
    sides: str = "both"  # "both" | "left" | "right"


@dataclass(frozen=True)
class Theme:
    sky_top: RGB
    sky_horizon: RGB
    skyline: str  # one of SKYLINES
    skyline_colour: RGB
    skyline_height_deg: float
    #: A tall, narrow shape on the horizon at a fixed world bearing ("the tree in the background").
    landmark_colour: RGB
    landmark_bearing_deg: float
    landmark_height_deg: float
    landmark_width_deg: float
    road: RGB
    centre_marking: RGB
    centre_style: str  # one of CENTRE_STYLES
    dash_period_m: float
    edge_line: RGB | None  # solid lines just inside both road edges, or none
    kerb_a: RGB
    kerb_b: RGB
    kerb_width_m: float
    kerb_length_m: float
    verge_a: RGB
    verge_b: RGB
    verge_stripe_m: float  # mown stripes across the verge (motion cue); 0 disables
    objects: RoadsideObjects

    def __post_init__(self) -> None:
        if self.skyline not in SKYLINES:
            raise ValueError(f"skyline must be one of {SKYLINES}, got {self.skyline!r}")
        if self.centre_style not in CENTRE_STYLES:
            raise ValueError(
                f"centre_style must be one of {CENTRE_STYLES}, got {self.centre_style!r}"
            )
        if self.objects.sides not in ("both", "left", "right"):
            raise ValueError(f"objects.sides must be both|left|right, got {self.objects.sides!r}")


#: The five named themes, one per named track; chosen to differ in every channel.
NAMED_THEMES: dict[str, Theme] = {
    # Alpine: blue sky, snowy grey mountains, white markings, red/white kerbs, pine trees.
    "track1": Theme(
        sky_top=(70, 120, 210),
        sky_horizon=(170, 200, 240),
        skyline="mountains",
        skyline_colour=(120, 125, 140),
        skyline_height_deg=9.0,
        landmark_colour=(250, 250, 255),
        landmark_bearing_deg=30.0,
        landmark_height_deg=14.0,
        landmark_width_deg=6.0,
        road=(90, 90, 95),
        centre_marking=(240, 240, 240),
        centre_style="dashed",
        dash_period_m=12.0,
        edge_line=(240, 240, 240),
        kerb_a=(210, 30, 30),
        kerb_b=(245, 245, 245),
        kerb_width_m=1.0,
        kerb_length_m=3.0,
        verge_a=(60, 140, 60),
        verge_b=(50, 125, 50),
        verge_stripe_m=8.0,
        objects=RoadsideObjects(
            height_m=9.0,
            width_m=3.0,
            lower=(100, 60, 30),
            upper=(20, 90, 40),
            split=0.3,
            spacing_m=25.0,
            offset_m=6.0,
        ),
    ),
    # Desert: pale yellow sky, sand dunes, yellow solid centre line, blue/yellow kerbs, cacti poles.
    "track2": Theme(
        sky_top=(220, 190, 120),
        sky_horizon=(250, 235, 190),
        skyline="dunes",
        skyline_colour=(200, 150, 90),
        skyline_height_deg=4.0,
        landmark_colour=(150, 60, 30),
        landmark_bearing_deg=150.0,
        landmark_height_deg=10.0,
        landmark_width_deg=4.0,
        road=(120, 105, 90),
        centre_marking=(250, 210, 0),
        centre_style="solid",
        dash_period_m=10.0,
        edge_line=None,
        kerb_a=(30, 60, 200),
        kerb_b=(250, 220, 30),
        kerb_width_m=1.2,
        kerb_length_m=4.0,
        verge_a=(210, 180, 120),
        verge_b=(200, 170, 110),
        verge_stripe_m=0.0,
        objects=RoadsideObjects(
            height_m=4.0,
            width_m=0.8,
            lower=(40, 120, 50),
            upper=(60, 150, 60),
            split=0.6,
            spacing_m=18.0,
            offset_m=4.0,
        ),
    ),
    # City at dusk: purple sky, dark block skyline, no centre line, orange edge lines, billboards.
    "track3": Theme(
        sky_top=(40, 20, 80),
        sky_horizon=(230, 110, 90),
        skyline="city",
        skyline_colour=(30, 30, 45),
        skyline_height_deg=12.0,
        landmark_colour=(255, 230, 60),
        landmark_bearing_deg=260.0,
        landmark_height_deg=22.0,
        landmark_width_deg=3.0,
        road=(55, 55, 60),
        centre_marking=(255, 255, 255),
        centre_style="none",
        dash_period_m=10.0,
        edge_line=(255, 140, 0),
        kerb_a=(20, 20, 20),
        kerb_b=(230, 230, 230),
        kerb_width_m=0.8,
        kerb_length_m=2.0,
        verge_a=(110, 110, 110),
        verge_b=(100, 100, 100),
        verge_stripe_m=4.0,
        objects=RoadsideObjects(
            height_m=6.0,
            width_m=7.0,
            lower=(70, 70, 70),
            upper=(230, 40, 160),
            split=0.45,
            spacing_m=45.0,
            offset_m=3.0,
        ),
    ),
    # Forest in autumn: grey overcast sky, dark tree line, white dashed line, green/white kerbs,
    # orange trees, right side only.
    "track4": Theme(
        sky_top=(150, 155, 160),
        sky_horizon=(205, 205, 205),
        skyline="forest",
        skyline_colour=(40, 70, 35),
        skyline_height_deg=6.0,
        landmark_colour=(180, 30, 30),
        landmark_bearing_deg=330.0,
        landmark_height_deg=16.0,
        landmark_width_deg=2.0,
        road=(75, 70, 70),
        centre_marking=(235, 235, 235),
        centre_style="dashed",
        dash_period_m=6.0,
        edge_line=None,
        kerb_a=(30, 150, 60),
        kerb_b=(240, 240, 240),
        kerb_width_m=1.0,
        kerb_length_m=2.5,
        verge_a=(90, 110, 40),
        verge_b=(80, 95, 35),
        verge_stripe_m=0.0,
        objects=RoadsideObjects(
            height_m=8.0,
            width_m=4.0,
            lower=(80, 50, 30),
            upper=(210, 110, 20),
            split=0.25,
            spacing_m=15.0,
            offset_m=5.0,
            sides="right",
        ),
    ),
    # Seaside (the pre-training track): turquoise sky, rolling green hills, red dashes,
    # red/yellow kerbs, white poles on both sides.
    "pretrain": Theme(
        sky_top=(30, 170, 200),
        sky_horizon=(190, 235, 240),
        skyline="hills",
        skyline_colour=(70, 160, 90),
        skyline_height_deg=5.0,
        landmark_colour=(240, 240, 240),
        landmark_bearing_deg=90.0,
        landmark_height_deg=12.0,
        landmark_width_deg=1.5,
        road=(105, 100, 110),
        centre_marking=(220, 30, 30),
        centre_style="dashed",
        dash_period_m=15.0,
        edge_line=(240, 240, 240),
        kerb_a=(230, 40, 40),
        kerb_b=(250, 230, 40),
        kerb_width_m=1.5,
        kerb_length_m=5.0,
        verge_a=(120, 170, 70),
        verge_b=(110, 160, 65),
        verge_stripe_m=12.0,
        objects=RoadsideObjects(
            height_m=3.0,
            width_m=0.4,
            lower=(245, 245, 245),
            upper=(220, 30, 30),
            split=0.8,
            spacing_m=12.0,
            offset_m=2.0,
        ),
    ),
}


def random_theme(seed: int) -> Theme:
    """A theme drawn from ``seed``: colours, styles, skyline, landmark and objects all vary."""
    rng = np.random.default_rng(seed)

    def colour(lo: int = 0, hi: int = 256) -> RGB:
        return tuple(int(c) for c in rng.integers(lo, hi, size=3))  # type: ignore[return-value]

    return Theme(
        sky_top=colour(0, 220),
        sky_horizon=colour(120, 256),
        skyline=str(rng.choice(SKYLINES)),
        skyline_colour=colour(0, 200),
        skyline_height_deg=float(rng.uniform(3, 12)),
        landmark_colour=colour(),
        landmark_bearing_deg=float(rng.uniform(0, 360)),
        landmark_height_deg=float(rng.uniform(8, 20)),
        landmark_width_deg=float(rng.uniform(1.5, 6)),
        road=colour(40, 130),
        centre_marking=colour(150, 256),
        centre_style=str(rng.choice(CENTRE_STYLES)),
        dash_period_m=float(rng.uniform(5, 15)),
        edge_line=colour(150, 256) if rng.random() < 0.5 else None,
        kerb_a=colour(),
        kerb_b=colour(),
        kerb_width_m=float(rng.uniform(0.8, 1.5)),
        kerb_length_m=float(rng.uniform(2, 5)),
        verge_a=(va := colour(40, 220)),
        verge_b=tuple(max(0, c - 12) for c in va),  # type: ignore[arg-type]
        verge_stripe_m=float(rng.choice([0.0, 4.0, 8.0, 12.0])),
        objects=RoadsideObjects(
            height_m=float(rng.uniform(2, 10)),
            width_m=float(rng.uniform(0.4, 7)),
            lower=colour(),
            upper=colour(),
            split=float(rng.uniform(0.2, 0.8)),
            spacing_m=float(rng.uniform(12, 45)),
            offset_m=float(rng.uniform(2, 6)),
            sides=str(rng.choice(["both", "left", "right"])),
        ),
    )
