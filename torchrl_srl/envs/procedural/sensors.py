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
        is_arc = arc_flag > 0.5
        beam = heading.unsqueeze(-1) + self.angles  # (B, n_beams)
        ux, uy = torch.cos(beam).unsqueeze(-1), torch.sin(beam).unsqueeze(-1)  # (B, n, 1)
        ox, oy = x.view(-1, 1, 1), y.view(-1, 1, 1)
        ex, ey = bx - ax, by - ay
        # Straight edges: solve o + t u = a + lam (b - a); a tiny tolerance at the ends, so that
        # a beam through the joint of two pieces hits one of them.
        wx, wy = ax - ox, ay - oy
        denom = ux * ey - uy * ex
        parallel = denom.abs() < _EPS
        inv = 1.0 / (denom + parallel)
        t_line = (wx * ey - wy * ex) * inv
        lam = (wx * uy - wy * ux) * inv
        line_ok = ~parallel & (lam >= -1e-9) & (lam <= 1 + 1e-9) & (t_line > _EPS) & ~is_arc
        best = torch.where(line_ok, t_line, math.inf)
        # Arc edges: |o + t u - c| = radius, keeping roots on the arc's side of its chord.
        dx, dy = ox - cx, oy - cy
        half_b = ux * dx + uy * dy
        disc = half_b * half_b - (dx * dx + dy * dy - radius * radius)
        root = torch.sqrt(disc.clamp(min=0.0))
        arc_ok = is_arc & (disc >= 0)
        for t in (-half_b - root, -half_b + root):
            qx, qy = ox + t * ux - ax, oy + t * uy - ay
            ok = arc_ok & (t > _EPS) & (side * (ex * qy - ey * qx) >= -1e-6)
            best = torch.where(ok, torch.minimum(best, t), best)
        reading = best.amin(-1).clamp(max=self.range_m)
        return torch.where(on_road.unsqueeze(-1), reading, TRACK_OFF_VALUE)
