"""Named tracks, procedural circuits and TORCS track files."""

import math

import numpy as np
import pytest
import torch

from torchrl_srl.envs.procedural import (
    TRACK_NAMES,
    LayoutParams,
    ProceduralRacingEnv,
    Segment,
    TrackLayout,
    generate_layout,
    load_torcs_layout,
    make_track,
)
from torchrl_srl.envs.procedural.themes import NAMED_THEMES
from torchrl_srl.envs.procedural.track import TORCS_TRACKS_DIR, make_layout

TORCS_G_TRACK_1 = TORCS_TRACKS_DIR / "road" / "g-track-1" / "g-track-1.xml"


def test_the_papers_four_tracks_and_a_pretraining_track_are_named():
    assert TRACK_NAMES == ("track1", "track2", "track3", "track4", "pretrain")


@pytest.mark.parametrize("name", TRACK_NAMES)
def test_every_named_track_loads_as_a_closed_circuit(name):
    track = make_track(name)
    layout = track.layout
    assert layout.closure_error_m() < 1e-6
    assert 1500 <= track.length_m <= 4000
    # The sampled centre line closes and has no jumps.
    xy = track.centre[:, :2]
    steps = (torch.roll(xy, -1, 0) - xy).norm(dim=-1)
    assert steps.max().item() == pytest.approx(track.spacing_m, rel=1e-3)
    # Heading turns by one full circle, counter-clockwise.
    turning = sum(seg.curvature * seg.length_m for seg in layout.segments)
    assert turning == pytest.approx(2 * math.pi)
    env = ProceduralRacingEnv(name, batch_size=1, pixels=True)
    obs = env.reset()
    assert (obs["track"] > 0).all()  # starts on the road


def test_named_tracks_differ_in_geometry_and_theme():
    layouts = {name: make_layout(name) for name in TRACK_NAMES}
    widths = {layout.width_m for layout in layouts.values()}
    lengths = {round(layout.length_m) for layout in layouts.values()}
    assert len(widths) >= 3 and len(lengths) == len(TRACK_NAMES)
    for a in TRACK_NAMES:
        for b in TRACK_NAMES:
            if a < b:
                ta, tb = NAMED_THEMES[a], NAMED_THEMES[b]
                # Every visual channel a pixel policy could latch on to differs.
                assert ta.sky_top != tb.sky_top and ta.road != tb.road
                assert ta.skyline != tb.skyline
                assert (ta.kerb_a, ta.kerb_b) != (tb.kerb_a, tb.kerb_b)
                assert ta.objects != tb.objects
                assert ta.landmark_bearing_deg != tb.landmark_bearing_deg


def test_procedural_layouts_are_deterministic_per_seed():
    a, b, c = generate_layout(5), generate_layout(5), generate_layout(6)
    assert a == b
    assert a != c
    params = LayoutParams(turns=(12, 14), radius_m=(25, 60), width_m=9.0)
    tight = generate_layout(5, params)
    assert tight.width_m == 9.0 and tight.closure_error_m() < 1e-6


def test_unknown_track_name_is_an_error_naming_the_choices():
    with pytest.raises(ValueError, match=r"unknown track 'monza'.*track1"):
        make_track("monza")


def test_a_radius_inside_the_road_is_rejected():
    with pytest.raises(ValueError, match=r"radius 5\.00 m"):
        TrackLayout("bad", (Segment(10.0, 1 / 5.0),), 12.0)


TORCS_XML = """<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE params SYSTEM "../../../../src/libs/tgf/params.dtd" [
<!ENTITY default-surfaces SYSTEM "../../../data/tracks/surfaces.xml">
]>
<params name="test" type="param" mode="mw">
  &default-surfaces;
  <section name="Main Track">
    <attnum name="width" unit="m" val="10.0"/>
    <section name="Track Segments">
      <section name="s1"><attstr name="type" val="str"/><attnum name="lg" unit="m" val="200"/></section>
      <section name="t1"><attstr name="type" val="lft"/><attnum name="radius" unit="m" val="50"/>
        <attnum name="arc" unit="deg" val="180"/></section>
      <section name="s2"><attstr name="type" val="str"/><attnum name="lg" unit="ft" val="656.168"/></section>
      <section name="t2"><attstr name="type" val="lft"/><attnum name="radius" unit="m" val="40"/>
        <attnum name="end radius" unit="m" val="60"/><attnum name="profil steps" val="8"/>
        <attnum name="arc" unit="rad" val="3.14159265358979"/></section>
    </section>
  </section>
</params>
"""


def test_a_torcs_format_file_gives_its_segments_and_width(tmp_path):
    path = tmp_path / "oval.xml"
    path.write_text(TORCS_XML)
    layout = load_torcs_layout(path)
    assert layout.width_m == 10.0
    assert layout.segments[0].length_m == pytest.approx(200.0)
    assert layout.segments[1].curvature == pytest.approx(1 / 50.0)
    assert layout.segments[1].length_m == pytest.approx(math.pi * 50.0)
    assert layout.segments[2].length_m == pytest.approx(200.0, rel=1e-6)  # feet converted
    spiral = layout.segments[3:]
    assert len(spiral) == 8  # "profil steps"
    radii = [1 / seg.curvature for seg in spiral]
    assert radii == sorted(radii) and 40 < radii[0] < radii[-1] < 60
    assert sum(seg.length_m * seg.curvature for seg in spiral) == pytest.approx(math.pi)


def test_a_malformed_torcs_file_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text(TORCS_XML.replace('val="str"', 'val="zigzag"', 1))
    with pytest.raises(
        ValueError, match=r"broken.xml: segment 's1': unknown segment type 'zigzag'"
    ):
        load_torcs_layout(path)
    path.write_text("<params><section name='Main Track'></section>")
    with pytest.raises(ValueError, match=r"broken\.xml"):
        load_torcs_layout(path)


@pytest.mark.skipif(
    not TORCS_G_TRACK_1.is_file(),
    reason=f"Debian's torcs-data is not installed ({TORCS_G_TRACK_1} missing)",
)
def test_a_real_torcs_track_file_loads_and_drives():
    layout = load_torcs_layout(TORCS_G_TRACK_1)
    # g-track-1: 15 m wide, about 2057 m long, plain arcs that close to the millimetre.
    assert layout.width_m == 15.0
    assert layout.length_m == pytest.approx(2057.56, abs=1.0)
    assert layout.closure_error_m() < 0.01
    env = ProceduralRacingEnv("torcs:g-track-1", batch_size=2, pixels=True)
    obs = env.reset()
    assert (obs["track"] > 0).all() and obs["pixels"].shape == (2, 3, 64, 64)


@pytest.mark.skipif(not TORCS_TRACKS_DIR.is_dir(), reason=f"{TORCS_TRACKS_DIR} missing")
def test_every_installed_torcs_track_loads():
    paths = sorted(TORCS_TRACKS_DIR.glob("*/*/*.xml"))
    paths = [p for p in paths if p.stem == p.parent.name]
    assert paths
    for path in paths:
        layout = load_torcs_layout(path)
        # Closure is exact for plain arcs; spiral turns leave a gap under 0.5% of the lap.
        assert layout.closure_error_m() < 0.005 * layout.length_m, path
        assert np.isfinite(layout.length_m)
