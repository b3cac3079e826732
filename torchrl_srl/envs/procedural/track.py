"""Track geometry: closed circuits of straights and constant-radius arcs.

A circuit is a :class:`TrackLayout`: a chain of :class:`Segment` s (length and signed curvature,
TORCS's ``str``/``lft``/``rgt`` segments) and one road width. Layouts come from
:func:`generate_layout` (procedural, from a seed), from :data:`TRACK_SPECS` (the named tracks), or
from a real TORCS track file (:func:`load_torcs_layout`). :class:`Track` turns a layout into the
tensors the simulator needs: a centre line sampled every metre (for projecting points onto the
track), the road edges as exact line segments and circular arcs (for the range finders) and the
roadside objects of the theme.

Coordinates: x, y in metres, headings in radians counter-clockwise from +x. ``s`` is the distance
along the centre line from the start line, ``d`` the signed lateral offset, positive to the left.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from torchrl_srl.envs.procedural.themes import NAMED_THEMES, Theme, random_theme

#: Where Debian's torcs-data package installs the tracks.
TORCS_TRACKS_DIR = Path("/usr/share/games/torcs/tracks")

#: Arcs longer than this are split, so that every edge arc spans less than a half circle (the
#: range finders test "on this arc" against the arc's chord).
_MAX_ARC_RAD = math.pi / 2
#: Range finders consider road edges within this arc length of the car (beam range 200 m, plus
#: margin for beams that cross the inside of a curve).
_EDGE_WINDOW_M = 260.0


@dataclass(frozen=True)
class Segment:
    """One centre-line piece: ``length_m`` of constant ``curvature`` (1/m, positive turns left)."""

    length_m: float
    curvature: float = 0.0


@dataclass(frozen=True)
class TrackLayout:
    """A closed circuit: segments from the start line and the road width."""

    name: str
    segments: tuple[Segment, ...]
    width_m: float

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError(f"track {self.name!r}: a layout needs at least one segment")
        if not self.width_m > 0:
            raise ValueError(f"track {self.name!r}: width_m must be > 0, got {self.width_m!r}")
        for seg in self.segments:
            if not seg.length_m > 0:
                raise ValueError(
                    f"track {self.name!r}: segment lengths must be > 0, got {seg.length_m!r}"
                )
            if seg.curvature != 0 and abs(1 / seg.curvature) <= self.width_m / 2:
                raise ValueError(
                    f"track {self.name!r}: radius {abs(1 / seg.curvature):.2f} m is not larger "
                    f"than half the road width ({self.width_m / 2} m)"
                )

    @property
    def length_m(self) -> float:
        return float(sum(s.length_m for s in self.segments))

    def closure_error_m(self) -> float:
        """Distance between the end of the last segment and the start line (0 when closed)."""
        x, y, _ = _integrate(self.segments)
        return float(math.hypot(x[-1], y[-1]))


def _integrate(segments: tuple[Segment, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start poses of every segment plus the final pose: x, y, heading arrays of len n+1."""
    n = len(segments)
    x, y, h = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    for i, seg in enumerate(segments):
        x[i + 1], y[i + 1], h[i + 1] = _advance(x[i], y[i], h[i], seg.length_m, seg.curvature)
    return x, y, h


def _advance(x, y, heading, length, curvature):
    """Pose after driving ``length`` along constant ``curvature`` (works on numpy arrays)."""
    length = np.asarray(length, dtype=np.float64)
    curvature = np.asarray(curvature, dtype=np.float64)
    end_heading = heading + curvature * length
    straight = np.abs(curvature) < 1e-12
    safe_k = np.where(straight, 1.0, curvature)
    dx = np.where(
        straight, length * np.cos(heading), (np.sin(end_heading) - np.sin(heading)) / safe_k
    )
    dy = np.where(
        straight, length * np.sin(heading), (np.cos(heading) - np.cos(end_heading)) / safe_k
    )
    return x + dx, y + dy, end_heading


# --- Procedural layouts --------------------------------------------------------------------------


@dataclass(frozen=True)
class LayoutParams:
    """Ranges a procedural circuit is drawn from (the geometry knobs that make tracks differ)."""

    turns: tuple[int, int] = (8, 12)
    turn_deg: tuple[float, float] = (30.0, 120.0)
    right_turn_prob: float = 0.25
    radius_m: tuple[float, float] = (30.0, 150.0)
    straight_m: tuple[float, float] = (30.0, 250.0)
    width_m: float = 12.0
    length_m: tuple[float, float] = (1500.0, 4000.0)


def generate_layout(
    seed: int, params: LayoutParams = LayoutParams(), name: str = ""
) -> TrackLayout:
    """A closed, non-self-intersecting circuit of alternating straights and arcs drawn from ``seed``.

    Turn angles are drawn and rescaled so that the heading turns by exactly one full circle; the
    position gap left at the end is closed by the smallest (least-squares) change of the straight
    lengths. Draws that need a straight shorter than 10 m, cross themselves or fall outside the
    length range are redrawn, deterministically.
    """
    rng = np.random.default_rng(seed)
    name = name or f"seed{seed}"
    for _ in range(500):
        layout = _draw_layout(rng, params, name)
        if layout is not None:
            return layout
    raise ValueError(f"could not draw a valid circuit from seed {seed} with {params}")


def _draw_layout(rng: np.random.Generator, p: LayoutParams, name: str) -> TrackLayout | None:
    n = int(rng.integers(p.turns[0], p.turns[1] + 1))
    angles = np.deg2rad(rng.uniform(*p.turn_deg, size=n))
    signs = np.where(rng.random(n) < p.right_turn_prob, -1.0, 1.0)
    left, right = angles[signs > 0].sum(), angles[signs < 0].sum()
    if left == 0:
        return None
    angles = np.where(signs > 0, angles * (2 * math.pi + right) / left, -angles)
    if np.abs(angles).max() > np.deg2rad(170):
        return None
    radii = rng.uniform(*p.radius_m, size=n)
    straights = rng.uniform(*p.straight_m, size=n)
    # Straight k follows turn k; its heading is the turning done so far.
    headings = np.cumsum(angles)
    directions = np.stack([np.cos(headings), np.sin(headings)])  # (2, n)
    # Arcs contribute their chords wherever they sit: rotation by the preceding straights does not
    # change them, so the end point is sum(arc chords) + directions @ straights.
    chords = _arc_chords(angles, radii)
    gap = chords.sum(axis=1) + directions @ straights
    delta = -directions.T @ np.linalg.solve(directions @ directions.T, gap)
    straights = straights + delta
    if straights.min() < 10.0:
        return None
    segments: list[Segment] = []
    for a, r, s in zip(angles, radii, straights, strict=True):
        segments.append(Segment(float(abs(a) * r), float(np.sign(a) / r)))
        segments.append(Segment(float(s)))
    # Start on the longest straight, so the grid sits on a straight as in TORCS.
    start = 2 * int(np.argmax(straights)) + 1
    segments = segments[start:] + segments[:start]
    layout = TrackLayout(name, tuple(segments), p.width_m)
    if not p.length_m[0] <= layout.length_m <= p.length_m[1]:
        return None
    if layout.closure_error_m() > 1e-6 or _self_intersects(layout):
        return None
    return layout


def _arc_chords(angles: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Chord vector of each arc in the world frame, given the turning done before it."""
    start_headings = np.concatenate([[0.0], np.cumsum(angles)[:-1]])
    x, y, _ = _advance(0.0, 0.0, start_headings, np.abs(angles) * radii, np.sign(angles) / radii)
    return np.stack([x, y])


def _self_intersects(layout: TrackLayout) -> bool:
    """True if two parts of the road, more than 40 m apart along the track, come too close."""
    s = np.arange(0.0, layout.length_m, 5.0)
    x, y, _, _ = _sample_layout(layout, s)
    dist = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    ds = np.abs(s[:, None] - s[None, :])
    ds = np.minimum(ds, layout.length_m - ds)
    return bool((dist[ds > 40.0] < 2.5 * layout.width_m).any())


def _sample_layout(layout: TrackLayout, s: np.ndarray):
    """Centre-line x, y, heading and curvature at distances ``s`` (m, in [0, length))."""
    x0, y0, h0 = _integrate(layout.segments)
    lengths = np.array([seg.length_m for seg in layout.segments])
    curv = np.array([seg.curvature for seg in layout.segments])
    starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    idx = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(starts) - 1)
    x, y, h = _advance(x0[idx], y0[idx], h0[idx], s - starts[idx], curv[idx])
    return x, y, h, curv[idx]


# --- TORCS track files ---------------------------------------------------------------------------

_UNITS = {None: 1.0, "m": 1.0, "ft": 0.3048, "km": 1000.0, "deg": math.pi / 180, "rad": 1.0}


def torcs_track_path(name: str, tracks_dir: Path = TORCS_TRACKS_DIR) -> Path:
    """``<tracks_dir>/<category>/<name>/<name>.xml`` for a track name ("forza", "road/forza")."""
    if "/" in name:
        category, name = name.split("/", 1)
        candidates = [tracks_dir / category / name / f"{name}.xml"]
    else:
        candidates = sorted(tracks_dir.glob(f"*/{name}/{name}.xml"))
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"no TORCS track {name!r} under {tracks_dir} (install Debian's torcs-data, or pass a path)"
    )


def load_torcs_layout(path: str | Path) -> TrackLayout:
    """Centre line and width from a TORCS track file (``tracks/<category>/<name>/<name>.xml``).

    Reads the ``Main Track`` width and its ``Track Segments`` (``str`` with ``lg``; ``lft``/``rgt``
    with ``radius``, ``arc`` and optional ``end radius``). A turn whose radius changes is split into
    ``profil steps`` arcs (or one per ``profil steps length`` metres) of linearly interpolated
    radius. Elevation, banking, side strips, per-segment width changes and pits are ignored: the
    stand-in drives the layout at the main-track width. The last segment rarely meets the start line
    exactly: the gap is millimetres on tracks of plain arcs, metres on tracks with many spiral
    turns (TORCS's own spiral construction differs in detail); it is reported by
    :meth:`TrackLayout.closure_error_m` and spread along the lap by the centre-line sampling.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8", errors="replace")
    # TORCS files pull shared sections in through external entities; drop them (we need none).
    text = re.sub(r"<!DOCTYPE[^\[>]*(\[.*?\])?\s*>", "", text, flags=re.S)
    text = re.sub(r"&[A-Za-z][\w.-]*;", "", text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ValueError(f"{path}: not a readable TORCS track file ({err})") from err
    main = _section(root, "Main Track", path)
    width = _num(main, "width", path)
    step_len = _num(main, "profil steps length", path, default=0.0)
    # Older files call the segment list "segments".
    try:
        segs_section = _section(main, "Track Segments", path)
    except ValueError:
        segs_section = _section(main, "segments", path)
    segments: list[Segment] = []
    for seg in segs_section.findall("section"):
        kind = _str(seg, "type", path)
        where = f"{path}: segment {seg.get('name')!r}"
        if kind == "str":
            segments.append(Segment(_num(seg, "lg", where)))
            continue
        if kind not in ("lft", "rgt"):
            raise ValueError(f"{where}: unknown segment type {kind!r} (expected str, lft or rgt)")
        sign = 1.0 if kind == "lft" else -1.0
        radius = _num(seg, "radius", where)
        end_radius = _num(seg, "end radius", where, default=radius)
        arc = _num(seg, "arc", where)
        steps = int(_num(seg, "profil steps", where, default=1.0))
        seg_step_len = _num(seg, "profil steps length", where, default=step_len)
        if end_radius != radius and steps <= 1 and seg_step_len > 0:
            steps = int(arc * (radius + end_radius) / 2 / seg_step_len) + 1
        steps = max(steps, 1) if end_radius != radius else 1
        # Equal-length steps whose angles add up to the turn's arc.
        radii = [radius + (end_radius - radius) * (k + 0.5) / steps for k in range(steps)]
        step_length = arc / sum(1 / r for r in radii)
        segments += [Segment(step_length, sign / r) for r in radii]
    name = path.stem
    return TrackLayout(name, tuple(segments), width)


def _section(node: ET.Element, name: str, where) -> ET.Element:
    for child in node.iter("section"):
        if child.get("name") == name:
            return child
    raise ValueError(f"{where}: no section {name!r}")


def _attr(node: ET.Element, tag: str, name: str) -> ET.Element | None:
    for child in node.findall(tag):
        if child.get("name") == name:
            return child
    return None


def _num(node: ET.Element, name: str, where, default: float | None = None) -> float:
    att = _attr(node, "attnum", name)
    if att is None:
        if default is None:
            raise ValueError(f"{where}: missing number {name!r}")
        return default
    unit = att.get("unit")
    if unit not in _UNITS:
        raise ValueError(f"{where}: unit {unit!r} of {name!r} not one of {sorted(_UNITS, key=str)}")
    return float(att.get("val")) * _UNITS[unit]


def _str(node: ET.Element, name: str, where) -> str:
    att = _attr(node, "attstr", name)
    if att is None:
        raise ValueError(f"{where}: missing {name!r}")
    return att.get("val", "")


# --- The named tracks ----------------------------------------------------------------------------


@dataclass(frozen=True)
class TrackSpec:
    seed: int
    params: LayoutParams
    theme: Theme


#: track1..track4 train/test (the paper's pool of four), pretrain the separate fifth track.
TRACK_SPECS: dict[str, TrackSpec] = {
    # Flowing: wide, long straights, fast sweepers.
    "track1": TrackSpec(
        11,
        LayoutParams(turns=(7, 9), radius_m=(60, 200), straight_m=(80, 300), width_m=14.0),
        NAMED_THEMES["track1"],
    ),
    # Technical: narrow, many tight turns and short straights, more right-handers.
    "track2": TrackSpec(
        22,
        LayoutParams(
            turns=(11, 14),
            radius_m=(25, 80),
            straight_m=(20, 150),
            right_turn_prob=0.35,
            width_m=10.0,
            length_m=(1500, 3500),
        ),
        NAMED_THEMES["track2"],
    ),
    # Mixed: medium width, a mix of hairpins and sweepers.
    "track3": TrackSpec(
        33,
        LayoutParams(turns=(9, 12), radius_m=(30, 160), straight_m=(40, 250), width_m=12.0),
        NAMED_THEMES["track3"],
    ),
    # Sweeping: few, long, constant-radius turns.
    "track4": TrackSpec(
        44,
        LayoutParams(
            turns=(6, 8), turn_deg=(50, 150), radius_m=(80, 250), straight_m=(50, 200), width_m=13.0
        ),
        NAMED_THEMES["track4"],
    ),
    "pretrain": TrackSpec(
        55,
        LayoutParams(turns=(8, 11), radius_m=(35, 140), straight_m=(40, 220), width_m=12.0),
        NAMED_THEMES["pretrain"],
    ),
}
TRACK_NAMES: tuple[str, ...] = tuple(TRACK_SPECS)


# --- Tensors for the simulator -------------------------------------------------------------------


@dataclass
class Track:
    """A layout and a theme as tensors on one device (float64 geometry).

    ``centre`` (N, 6): x, y, tangent x, tangent y, curvature, s of the centre line sampled every
    ``spacing_m`` (~1 m). ``edges``: the road edges as primitives (line segments and arcs), two per
    centre-line segment piece (left, right), see :meth:`edge_window`. ``objects`` (K, 7): roadside
    object x, y, s, width, height, lower and upper palette slots are kept by the camera.
    """

    layout: TrackLayout
    theme: Theme
    device: torch.device
    length_m: float = field(init=False)
    half_width_m: float = field(init=False)
    spacing_m: float = field(init=False)
    centre: torch.Tensor = field(init=False)
    edges: dict[str, torch.Tensor] = field(init=False)
    edge_first: torch.Tensor = field(init=False)
    edge_window: int = field(init=False)
    objects_xy: torch.Tensor = field(init=False)
    objects_s: torch.Tensor = field(init=False)

    def __post_init__(self) -> None:
        layout = self.layout
        self.length_m = layout.length_m
        self.half_width_m = layout.width_m / 2
        n = max(math.ceil(self.length_m / 1.0), 8)
        self.spacing_m = self.length_m / n
        s = np.arange(n) * self.spacing_m
        x, y, h, k = _sample_layout(layout, s)
        x, y = _spread_closure_gap(layout, s, x, y)
        dev = self.device
        self.centre = torch.tensor(
            np.stack([x, y, np.cos(h), np.sin(h), k, s], axis=1), dtype=torch.float64, device=dev
        )
        # Rows of wrap-around padding for :meth:`project`: enough for the camera's view distance.
        self._pad = math.ceil(200.0 / self.spacing_m)
        self._padded_cache: dict = {}  # by dtype (and kind): see _padded
        # The centre-line sample (int64) of each row of the padded table.
        rows = torch.arange(len(self.centre) + 2 * self._pad, device=dev)
        self._sample_of_row = torch.remainder(rows - self._pad, len(self.centre))
        self._build_edges()
        self._build_objects()

    # Edges ---------------------------------------------------------------------------------------
    def _build_edges(self) -> None:
        pieces: list[Segment] = []
        for seg in self.layout.segments:
            parts = max(1, math.ceil(abs(seg.curvature) * seg.length_m / _MAX_ARC_RAD))
            pieces += [Segment(seg.length_m / parts, seg.curvature)] * parts
        lengths = np.array([p.length_m for p in pieces])
        curv = np.array([p.curvature for p in pieces])
        s0 = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        hw = self.half_width_m
        rows = []
        for side in (1.0, -1.0):  # left edge, right edge
            xa, ya, ha, _ = _sample_layout(self.layout, s0)
            xb, yb, hb = _advance(xa, ya, ha, lengths, curv)
            xm, ym, hm = _advance(xa, ya, ha, lengths / 2, curv)
            a = np.stack([xa - side * hw * np.sin(ha), ya + side * hw * np.cos(ha)], 1)
            b = np.stack([xb - side * hw * np.sin(hb), yb + side * hw * np.cos(hb)], 1)
            m = np.stack([xm - side * hw * np.sin(hm), ym + side * hw * np.cos(hm)], 1)
            is_arc = np.abs(curv) > 1e-12
            safe_k = np.where(is_arc, curv, 1.0)
            centre = np.stack([xa - np.sin(ha) / safe_k, ya + np.cos(ha) / safe_k], 1)
            radius = np.abs(1 / safe_k - side * hw)
            chord = b - a
            mid_side = np.sign(chord[:, 0] * (m - a)[:, 1] - chord[:, 1] * (m - a)[:, 0])
            rows.append(
                np.concatenate(
                    [a, b, centre, radius[:, None], mid_side[:, None], is_arc[:, None]], 1
                )
            )
        # (P, 2 sides, 9): a(2) b(2) centre(2) radius side is_arc
        table = torch.tensor(np.stack(rows, 1), dtype=torch.float64, device=self.device)
        self.edges = {
            "a": table[..., 0:2],
            "b": table[..., 2:4],
            "centre": table[..., 4:6],
            "radius": table[..., 6],
            "side": table[..., 7],
            "is_arc": table[..., 8] > 0.5,
        }
        # For each centre-line sample, the first edge piece within the window behind it, and the
        # window size (pieces) that covers +-_EDGE_WINDOW_M everywhere on the track.
        n_pieces = len(pieces)
        s_samples = self.centre[:, 5].cpu().numpy()
        s_end = s0 + lengths
        if self.length_m <= 2 * _EDGE_WINDOW_M:
            self.edge_first = torch.zeros(len(s_samples), dtype=torch.long, device=self.device)
            self.edge_window = n_pieces
            return
        ends_ext = np.concatenate([s_end - self.length_m, s_end, s_end + self.length_m])
        first = np.searchsorted(ends_ext, s_samples - _EDGE_WINDOW_M, side="right")
        last = np.searchsorted(ends_ext, s_samples + _EDGE_WINDOW_M, side="right")
        self.edge_window = min(int((last - first).max()) + 1, n_pieces)
        self.edge_first = torch.tensor(
            (first - n_pieces) % n_pieces, dtype=torch.long, device=self.device
        )

    # Objects -------------------------------------------------------------------------------------
    def _build_objects(self) -> None:
        style = self.theme.objects
        rng = np.random.default_rng(zlib.crc32(self.layout.name.encode()))
        sides = {"both": (1.0, -1.0), "left": (1.0,), "right": (-1.0,)}[style.sides]
        n = max(int(self.length_m // style.spacing_m), 1)
        s_list, side_list = [], []
        for side in sides:
            jitter = rng.uniform(-0.3, 0.3, size=n) * style.spacing_m
            s_list.append((np.arange(n) * style.spacing_m + jitter) % self.length_m)
            side_list.append(np.full(n, side))
        s = np.concatenate(s_list)
        side = np.concatenate(side_list)
        order = np.argsort(s)
        s, side = s[order], side[order]
        x, y, h, _ = _sample_layout(self.layout, s)
        offset = self.half_width_m + self.theme.kerb_width_m + style.offset_m + style.width_m / 2
        xy = np.stack([x - side * offset * np.sin(h), y + side * offset * np.cos(h)], 1)
        self.objects_xy = torch.tensor(xy, dtype=torch.float64, device=self.device)
        self.objects_s = torch.tensor(s, dtype=torch.float64, device=self.device)

    # Queries -------------------------------------------------------------------------------------
    def project(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        hint: torch.Tensor,
        hint_offset: torch.Tensor | float = 0.0,
        iterations: int = 3,
        with_index: bool = True,
        with_heading: bool = True,
    ) -> tuple[torch.Tensor | None, torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """Track coordinates of points near centre-line sample ``hint`` (+ ``hint_offset`` samples).

        Returns (nearest sample index in [0, N), or None unless ``with_index``; s; d; track
        heading, or None unless ``with_heading``). ``s`` is *not* wrapped: it
        continues past the lap length (or below 0) where the points lie beyond the start line as
        seen from ``hint``, so that s along an image row is continuous; wrap it with
        ``remainder(s, length_m)`` for the distance from the start line. Each iteration jumps to
        the sample nearest the point's along-track offset; the last step uses the sample's
        curvature, so d and s are exact on straights and constant-radius arcs; the iterations stop
        early once no point moves (the rest would not change anything). The hint must be
        within ~150 m of the answer. Works in the dtype of ``x`` (float32 for the camera's many
        points), without ``torch.where`` and on contiguous operands (both slow on CPU).
        """
        table = self._padded(x.dtype)  # (8, rows): x, y, tx, ty, -(x tx + y ty), k, s, heading
        steps = self._padded(x.dtype, jumps=True)  # (3, rows): tx, ty, -(x tx + y ty) / spacing
        shape = x.shape
        idx = (hint.to(x.dtype) + (self._pad + hint_offset)).expand(shape)
        last = float(table.shape[1] - 1)
        for iteration in range(iterations):
            # Samples along the track from the sample, ((x, y) . t - (sample . t)) / spacing:
            # two fused ops.
            tx, ty, c = steps.index_select(1, idx.long().reshape(-1)).view(3, *shape).unbind()
            jump = torch.addcmul(c, x, tx).addcmul_(y, ty).round_()
            if iteration < iterations - 1 and not jump.any():
                break  # at the nearest sample already: the other iterations would not move
            idx = torch.add(idx, jump).clamp_(0.0, last)
        rows = idx.long().reshape(-1)
        cols = table.index_select(1, rows).view(8, *shape)
        px, py, tx, ty, _, k, s0, h0 = cols.unbind(0)
        ex, ey = x - px, y - py
        along = torch.addcmul(ex * tx, ey, ty)
        lateral = torch.addcmul(ey * tx, ex, ty, value=-1.0)
        # On the arc of curvature k through the sample (exact there; on a straight, k = 0, it
        # reduces to d = lateral, ds = along): d = (2 l - k (l^2 + a^2)) / (1 + |k| rho) with rho
        # the distance to the arc's centre, and ds = atan(t) / |k| with t = |k| a / (1 - k l).
        # After the iterations |a| <= spacing / 2 << radius, so atan(t) / t is its series
        # 1 - t^2/3 + t^4/5 (error < t^6/7 < 1e-9 for radii above 10 m).
        # Points beyond an arc's centre (far off the road) would divide by <= 0: clamp, so that
        # they come out finite, far from the road, instead of NaN.
        one_minus_kl = torch.rsub(k * lateral, 1.0).clamp_(min=1e-3)  # 1 - k l
        k_along = k * along
        k_rho = torch.hypot(k_along, one_minus_kl)
        square = torch.addcmul(lateral * lateral, along, along)
        d = torch.addcmul(2.0 * lateral, k, square, value=-1.0).div_(k_rho.add_(1.0))
        t2 = k_along.div_(one_minus_kl).square_()
        one, minus_third = self._series_constants(x.dtype)
        series = torch.addcmul(one, torch.add(minus_third, t2, alpha=0.2), t2)
        ds = series.mul_(along).div_(one_minus_kl)
        index = heading = None
        if with_index:
            index = self._sample_of_row.index_select(0, rows).view(shape)
        if with_heading:
            heading = torch.addcmul(h0, k, ds)
        return index, s0 + ds, d, heading

    def _padded(self, dtype: torch.dtype, jumps: bool = False) -> torch.Tensor:
        """The centre table, column-major (8, N + 2 pad): x, y, tx, ty, -(x tx + y ty), k, s
        (continued past the ends, unwrapped), heading; ``_pad`` wrapped samples before and after.
        ``jumps``: its rows 2-4 divided by the spacing (what a projection iteration reads).

        Indices then never need a modulo (slow for integers on CPU); one copy per dtype.
        """
        if jumps:
            table = self._padded_cache.get((dtype, "jumps"))
            if table is None:
                table = self._padded(torch.float64)[2:5] / self.spacing_m
                table = self._padded_cache[dtype, "jumps"] = table.to(dtype).contiguous()
            return table
        table = self._padded_cache.get(dtype)
        if table is None:
            n = self.centre.shape[0]
            rows = torch.arange(-self._pad, n + self._pad, device=self.device)
            x, y, tx, ty, k, _ = self.centre[torch.remainder(rows, n)].unbind(1)
            s = rows.to(torch.float64) * self.spacing_m
            columns = [x, y, tx, ty, -(x * tx + y * ty), k, s, torch.atan2(ty, tx)]
            table = torch.stack(columns).contiguous().to(dtype)
            self._padded_cache[dtype] = table
        return table

    def _series_constants(self, dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
        """1 and -1/3 as 0-dim tensors of ``dtype`` (one op each where a Python scalar needs
        two)."""
        constants = self._padded_cache.get((dtype, "series"))
        if constants is None:
            constants = torch.tensor([1.0, -1.0 / 3.0], dtype=dtype, device=self.device).unbind()
            self._padded_cache[dtype, "series"] = constants
        return constants

    def index_at(self, s: torch.Tensor) -> torch.Tensor:
        """The centre-line sample nearest distance ``s``."""
        n = self.centre.shape[0]
        return torch.round(s / self.spacing_m).long() % n

    def pose_at(self, s: torch.Tensor, d: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """World x, y and track heading of the point at (s, d); exact between samples."""
        idx = torch.floor(s / self.spacing_m).long() % self.centre.shape[0]
        row = self.centre[idx]
        u = s - row[..., 5]
        u = torch.where(u < 0, u + self.length_m, u)
        x0, y0 = row[..., 0], row[..., 1]
        h0 = torch.atan2(row[..., 3], row[..., 2])
        k = row[..., 4]
        h1 = h0 + k * u
        straight = k.abs() < 1e-12
        sk = torch.where(straight, 1.0, k)
        x = x0 + torch.where(straight, u * torch.cos(h0), (torch.sin(h1) - torch.sin(h0)) / sk)
        y = y0 + torch.where(straight, u * torch.sin(h0), (torch.cos(h0) - torch.cos(h1)) / sk)
        return x - d * torch.sin(h1), y + d * torch.cos(h1), h1


def _spread_closure_gap(layout: TrackLayout, s, x, y):
    """Spread a small closure gap (TORCS files) linearly along the lap, so the samples close."""
    x_end, y_end, _ = _integrate(layout.segments)
    gap = np.array([x_end[-1], y_end[-1]])
    frac = s / layout.length_m
    return x - frac * gap[0], y - frac * gap[1]


def make_layout(name: str) -> TrackLayout:
    """A named track (:data:`TRACK_NAMES`), ``"torcs:<name>"`` or a path to a TORCS file."""
    if name in TRACK_SPECS:
        spec = TRACK_SPECS[name]
        return generate_layout(spec.seed, spec.params, name)
    if name.startswith("torcs:"):
        return load_torcs_layout(torcs_track_path(name.removeprefix("torcs:")))
    if name.endswith(".xml"):
        return load_torcs_layout(name)
    check_track_name(name)


def check_track_name(name: str) -> None:
    """``ValueError`` naming what :func:`make_layout` accepts, unless it accepts ``name``."""
    if name not in TRACK_SPECS and not name.startswith("torcs:") and not name.endswith(".xml"):
        raise ValueError(
            f"unknown track {name!r}: expected one of {TRACK_NAMES}, 'torcs:<name>' (Debian's "
            "torcs-data) or a path to a TORCS track .xml"
        )


def make_track(track: str | TrackLayout | Track, device: torch.device | str | None = None) -> Track:
    """A :class:`Track` on ``device`` from a name, a layout or a track (moved if needed)."""
    device = torch.device(device if device is not None else "cpu")
    if isinstance(track, Track):
        return track if track.device == device else Track(track.layout, track.theme, device)
    layout = track if isinstance(track, TrackLayout) else make_layout(track)
    if layout.name in NAMED_THEMES:
        theme = NAMED_THEMES[layout.name]
    else:
        theme = random_theme(zlib.crc32(layout.name.encode()))
    return Track(layout, theme, device)
