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

    def __call__(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        heading: torch.Tensor,
        index: torch.Tensor,
        on_road: torch.Tensor,
    ) -> torch.Tensor:
        """Readings (B, n_beams) for cars at (x, y, heading), nearest centre sample ``index``."""
        track = self.track
        edges = track.edges
        n_pieces = edges["a"].shape[0]
        pieces = (track.edge_first[index].unsqueeze(-1) + self._offsets) % n_pieces  # (B, M)
        # Edge parameters per car: (B, 1, M*2, ...), the beam axis broadcast in dim 1.
        a = edges["a"][pieces].flatten(1, 2).unsqueeze(1)
        b = edges["b"][pieces].flatten(1, 2).unsqueeze(1)
        centre = edges["centre"][pieces].flatten(1, 2).unsqueeze(1)
        radius = edges["radius"][pieces].flatten(1, 2).unsqueeze(1)
        side = edges["side"][pieces].flatten(1, 2).unsqueeze(1)
        is_arc = edges["is_arc"][pieces].flatten(1, 2).unsqueeze(1)
        beam = heading.unsqueeze(-1) + self.angles  # (B, n_beams)
        ux, uy = torch.cos(beam).unsqueeze(-1), torch.sin(beam).unsqueeze(-1)  # (B, n, 1)
        ox, oy = x.view(-1, 1, 1), y.view(-1, 1, 1)
        ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
        ex, ey = bx - ax, by - ay
        # Straight edges: solve o + t u = a + lam (b - a).
        wx, wy = ax - ox, ay - oy
        denom = ux * ey - uy * ex
        safe = torch.where(denom.abs() > _EPS, denom, 1.0)
        t_line = (wx * ey - wy * ex) / safe
        lam = (wx * uy - wy * ux) / safe
        # Small tolerances at the ends: a beam through the joint of two pieces must hit one.
        line_ok = (denom.abs() > _EPS) & (lam >= -1e-9) & (lam <= 1 + 1e-9) & (t_line > _EPS)
        # Arc edges: |o + t u - c| = radius, keeping roots on the arc's side of its chord.
        cx, cy = ox - centre[..., 0], oy - centre[..., 1]
        half_b = ux * cx + uy * cy
        disc = half_b * half_b - (cx * cx + cy * cy - radius * radius)
        root = torch.sqrt(disc.clamp(min=0.0))
        best = torch.full_like(denom, math.inf)
        for t in (-half_b - root, -half_b + root):
            qx, qy = ox + t * ux - ax, oy + t * uy - ay
            on_arc = side * (ex * qy - ey * qx) >= -1e-6
            ok = is_arc & (disc >= 0) & (t > _EPS) & on_arc
            best = torch.where(ok, torch.minimum(best, t), best)
        best = torch.where(~is_arc & line_ok, t_line, best)
        reading = best.amin(-1).clamp(max=self.range_m)
        return torch.where(on_road.unsqueeze(-1), reading, TRACK_OFF_VALUE)
