"""Range finders: distance from the car to the road edge along 19 beams (paper §IV).

Beams leave the car's centre at ``TRACK_SENSOR_ANGLES_DEG`` relative to its heading (positive to
the left) and stop at the first road edge they cross, at most ``TRACK_SENSOR_RANGE_M`` away. The
edges are exact: line segments along straights and circular arcs along turns, so the readings are
exact on both (no ray marching). Only edge pieces within a window of arc length around the car are
tested, so the cost does not grow with the lap length. While the car is off the road (|d| > half
width) every reading is ``TRACK_OFF_VALUE`` (-1), as in the paper and in SCR. Readings are in
metres; :func:`torchrl_srl.envs.normalisation.normalise_track` scales them for the network.
"""

from __future__ import annotations

import math

import torch

from torchrl_srl.envs.constants import (
    TRACK_OFF_VALUE,
    TRACK_SENSOR_ANGLES_DEG,
    TRACK_SENSOR_RANGE_M,
)
from torchrl_srl.envs.procedural.track import Track

_EPS = 1e-9
_MISS = 1e9  # the distance read by a beam that misses an edge piece


class RangeFinders:
    def __init__(
        self,
        track: Track,
        angles_deg: tuple[float, ...] = TRACK_SENSOR_ANGLES_DEG,
        range_m: float = TRACK_SENSOR_RANGE_M,
    ) -> None:
        self.track = track
        self.range_m = range_m
        self.angles = torch.tensor(
            [math.radians(a) for a in angles_deg], dtype=torch.float64, device=track.device
        )
        self._offsets = torch.arange(track.edge_window, device=track.device)
        # Edge pieces as one (9, P + window, 2) table (a, b, centre, radius, side, is_arc per
        # piece and side), the first ``window`` pieces repeated at the end: no modulo needed.
        edges = track.edges
        table = torch.cat(
            [
                edges["a"].permute(2, 0, 1),
                edges["b"].permute(2, 0, 1),
                edges["centre"].permute(2, 0, 1),
                edges["radius"].unsqueeze(0),
                edges["side"].unsqueeze(0),
                edges["is_arc"].to(torch.float64).unsqueeze(0),
            ]
        )
        table = torch.cat([table, table[:, : track.edge_window]], 1)
        self._table = table.contiguous()
        self._first = track.edge_first

    def __call__(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        heading: torch.Tensor,
        index: torch.Tensor,
        on_road: torch.Tensor,
    ) -> torch.Tensor:
        """Readings (B, n_beams) for cars at (x, y, heading), nearest centre sample ``index``."""
        pieces = self._first[index].unsqueeze(-1) + self._offsets  # (B, M), padded table
        # (9, B, 1, 2M): the beam axis broadcasts in dim 2; one gather for every parameter.
        params = self._table.index_select(1, pieces.view(-1)).view(9, pieces.shape[0], 1, -1)
        ax, ay, bx, by, cx, cy, radius, side, arc_flag = params.unbind(0)
        # Per (car, piece) terms in float64, relative to the car; only the (car, beam, piece)
        # products run in float32. |c|^2 - r^2 is formed in float64 because it cancels badly for
        # large radii.
        ox, oy = x.view(-1, 1, 1), y.view(-1, 1, 1)
        ax, ay, cx, cy = ax - ox, ay - oy, cx - ox, cy - oy
        ex, ey = bx - ox - ax, by - oy - ay
        f32 = torch.float32
        t_numerator = (ax * ey - ay * ex).to(f32)  # o + t u = a + lam e, o at the origin
        chord_cross = (ex * ay - ey * ax).to(f32)
        tolerance = (1e-3 * torch.sqrt(ex * ex + ey * ey)).to(f32)  # 1 mm past a piece's end
        c_term = (cx * cx + cy * cy - radius * radius).to(f32)
        ax, ay, ex, ey, cx, cy = (v.to(f32) for v in (ax, ay, ex, ey, cx, cy))
        side = side.to(f32)
        is_arc = arc_flag > 0.5
        beam = heading.unsqueeze(-1) + self.angles  # (B, n_beams)
        ux = torch.cos(beam).to(f32).unsqueeze(-1)  # (B, n, 1)
        uy = torch.sin(beam).to(f32).unsqueeze(-1)
        # Straight edges; a small tolerance at the ends, so that a beam through the joint of two
        # pieces hits one of them.
        denom = ux * ey - uy * ex
        parallel = denom.abs() < _EPS
        inv = 1.0 / (denom + parallel)
        t_line = t_numerator * inv
        lam = (ax * uy - ay * ux) * inv
        line_ok = ~parallel & (lam >= -1e-6) & (lam <= 1 + 1e-6) & (t_line > _EPS) & ~is_arc
        # Misses read _MISS (the range cap removes it), by arithmetic: torch.where is slow on CPU.
        best = t_line * line_ok + (~line_ok) * _MISS
        # Arc edges: |t u - c| = radius; a root is on the arc if it lies on the arc's side of the
        # chord: side * cross(e, t u - a) = side * (-t denom - chord_cross) >= -tolerance.
        half_b = -(ux * cx + uy * cy)
        disc = half_b * half_b - c_term
        root = torch.sqrt(disc.clamp(min=0.0))
        arc_ok = is_arc & (disc >= 0)
        for t in (-half_b - root, -half_b + root):
            on_arc = side * (-t * denom - chord_cross) >= -tolerance
            ok = arc_ok & (t > _EPS) & on_arc
            best = torch.minimum(best, t * ok + (~ok) * _MISS)
        reading = best.amin(-1).clamp(max=self.range_m)
        return torch.where(on_road.unsqueeze(-1), reading.to(x.dtype), TRACK_OFF_VALUE)
