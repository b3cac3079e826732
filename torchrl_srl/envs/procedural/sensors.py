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
        # Edge pieces as one (10, P + window, 2) table, the first ``window`` pieces repeated at the
        # end (no modulo needed). Per piece and side: start a, chord e = b - a, arc centre, -r^2,
        # the arc's side of its chord, and two terms that make each kind of piece fail the other
        # kind's test: an offset of the chord parameter (arcs: out of [0, 1]) and the 1 mm
        # tolerance past an arc's ends (straights: -1e30, no root is ever on them). Finite
        # sentinels, not NaN: NaN (and sqrt of a negative) take slow paths on CPU.
        edges = track.edges
        is_arc = edges["is_arc"]
        chord = edges["b"] - edges["a"]
        table = torch.cat(
            [
                edges["a"].permute(2, 0, 1),
                chord.permute(2, 0, 1),
                edges["centre"].permute(2, 0, 1),
                -(edges["radius"] ** 2).unsqueeze(0),
                edges["side"].unsqueeze(0),
                torch.where(is_arc, 1e6, 0.0).unsqueeze(0),
                torch.where(is_arc, 1e-3 * chord.norm(dim=-1), -1e30).unsqueeze(0),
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
        """Readings (B, n_beams) for cars at (x, y, heading), nearest centre sample ``index``.

        In float64 throughout, on (car, beam, piece) tensors of a few thousand elements, where
        the cost is mostly the number of tensor operations.
        """
        pieces = self._first[index].unsqueeze(-1) + self._offsets  # (B, M), padded table
        # (10, B, 1, 2M): the beam axis broadcasts in dim 2; one gather for every parameter.
        params = self._table.index_select(1, pieces.view(-1)).view(10, pieces.shape[0], 1, -1)
        ax, ay, ex, ey, cx, cy, minus_r2, side, lam_offset, tolerance = params.unbind(0)
        # Relative to the car (at the origin): a beam o + t u meets the chord a + lam e at
        # t = cross(a, e) / cross(u, e), lam = cross(a, u) / cross(u, e). The (car, beam,
        # piece) tensors are formed in place where they can be: fewer of them to keep in cache.
        ox, oy = x.view(-1, 1, 1), y.view(-1, 1, 1)
        ax, ay, cx, cy = ax - ox, ay - oy, cx - ox, cy - oy
        cross_ae = ax * ey - ay * ex
        beam = heading.unsqueeze(-1) + self.angles  # (B, n_beams)
        ux, uy = torch.cos(beam).unsqueeze(-1), torch.sin(beam).unsqueeze(-1)  # (B, n, 1)
        denom = torch.mul(ux, ey).sub_(uy * ex)
        inv = denom.reciprocal()  # parallel beams: inf, and the tests below fail
        # Straight edges; a small tolerance at the ends, so that a beam through the joint of two
        # pieces hits one of them.
        t_line = cross_ae * inv
        lam = torch.mul(ax, uy).sub_(ay * ux).mul_(inv).add_(lam_offset)
        line_ok = (lam.sub_(0.5).abs_() <= 0.5 + 1e-6).logical_and_(t_line > _EPS)
        best = torch.where(line_ok, t_line, _MISS)
        # Arc edges: |t u - c| = radius, t = b +- sqrt(b^2 - |c|^2 + r^2) with b = u . c. A root
        # is on the arc if it lies on the arc's side of the chord: side * cross(e, t u - a) =
        # -side (t denom + cross(e, a)) >= -tol, that is side * denom * t <= tol + side *
        # cross(a, e). |c|^2 - r^2 is formed in float64 because it cancels badly for large radii.
        b = torch.mul(ux, cx).add_(uy * cy)
        disc = torch.mul(b, b).sub_(cx * cx + cy * cy + minus_r2)
        root = disc.clamp(min=0.0)
        # A beam that misses the circle (disc < 0): both roots pushed far out of range (any disc
        # below -1e-15 m^2, under float64's resolution of b^2, gives a push above 1000 m).
        b.add_(disc.sub_(root), alpha=-1e18)
        root.sqrt_()
        side_denom = denom.mul_(side)
        limit = torch.addcmul(tolerance, side, cross_ae)
        for t in (b - root, b.add_(root)):
            ok = (side_denom * t <= limit).logical_and_(t > _EPS)
            best = torch.minimum(best, torch.where(ok, t, _MISS))
        reading = best.amin(-1).clamp_(max=self.range_m)
        return torch.where(on_road.unsqueeze(-1), reading, TRACK_OFF_VALUE)
