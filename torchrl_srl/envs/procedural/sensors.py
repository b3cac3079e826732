"""Range finders: distance from the car to the road edge along 19 beams (paper §IV).

Beams leave the car's centre at ``TRACK_SENSOR_ANGLES_DEG`` relative to its heading (positive to
the left) and stop at the first road edge they cross, at most ``TRACK_SENSOR_RANGE_M`` away. The
edges are exact: line segments along straights and circular arcs along turns, so the readings are
exact on both (no ray marching). Only edge pieces within a window of arc length around the car are
tested, each by its own kind's test (straights and arcs are kept apart), so the cost does not grow
with the lap length. While the car is off the road (|d| > half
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
        # Straight and arc edge pieces in two tables, each tested only with its own kind's
        # test: per kind, the pieces of that kind in each centre sample's window (consecutive in
        # the kind's own order) start at ``first`` and are at most ``window`` long; a window
        # that holds fewer also tests the next few pieces of that kind, which changes nothing
        # (a beam from the road leaves it through an edge within the window first). Per piece
        # and side, rows (k, pieces + window, 2), the first ``window`` pieces repeated at the
        # end (no modulo needed): the points a and (arcs) the centre c first, so that one
        # subtraction puts them relative to the car, then the chord e = b - a; arcs also -r^2,
        # the arc's side of its chord and a 1 mm tolerance past their ends. Finite values only:
        # NaN (and sqrt of a negative) take slow paths on CPU.
        edges = track.edges
        chord = edges["b"] - edges["a"]
        params = torch.cat(
            [
                edges["a"].permute(2, 0, 1),
                edges["centre"].permute(2, 0, 1),
                chord.permute(2, 0, 1),
                -(edges["radius"] ** 2).unsqueeze(0),
                edges["side"].unsqueeze(0),
                (1e-3 * chord.norm(dim=-1)).unsqueeze(0),
            ]
        )  # (9, P, 2)
        is_arc = edges["is_arc"][:, 0]
        dev = track.device
        self._kinds = []
        line_rows = [0, 1, 4, 5]  # a, e
        for members, rows, test in (
            (~is_arc, line_rows, self._lines),
            (is_arc, list(range(9)), self._arcs),
        ):
            ids = members.nonzero().squeeze(-1)
            if ids.numel() == 0:
                continue
            first, window = _kind_windows(members, track.edge_first, track.edge_window)
            table = params[rows].index_select(1, ids)
            reps = -(-(ids.numel() + window) // ids.numel())  # whole copies, then cut
            table = torch.cat([table] * reps, 1)[:, : ids.numel() + window]
            # Per centre sample, the ids of its window's pieces in the padded table, (N, M).
            pieces = first.to(dev).unsqueeze(-1) + torch.arange(window, device=dev)
            self._kinds.append((table.contiguous(), pieces, test))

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
        the cost is the number of tensor operations and their size.
        """
        origin = torch.stack([x, y, x, y]).view(4, -1, 1, 1)  # twice: for a and for c
        beam = heading.unsqueeze(-1) + self.angles  # (B, n_beams)
        ux, uy = torch.cos(beam).unsqueeze(-1), torch.sin(beam).unsqueeze(-1)  # (B, n, 1)
        nearest = []
        for table, pieces_of_sample, test in self._kinds:  # straights, then arcs
            pieces = pieces_of_sample.index_select(0, index)  # (B, M), padded table
            # (k, B, 1, 2M): the beam axis broadcasts in dim 2; one gather for every parameter.
            params = table.index_select(1, pieces.view(-1)).view(len(table), len(index), 1, -1)
            nearest.append(test(params, origin, ux, uy))
        best = nearest[0] if len(nearest) == 1 else torch.minimum(*nearest)
        reading = best.clamp_(max=self.range_m)
        return torch.where(on_road.unsqueeze(-1), reading, TRACK_OFF_VALUE)

    @staticmethod
    def _lines(params, origin, ux, uy) -> torch.Tensor:
        """Nearest hit (B, n_beams) on straight pieces; _MISS where none.

        Relative to the car (at the origin): a beam o + t u meets the chord a + lam e at
        t = cross(a, e) / cross(u, e), lam = cross(a, u) / cross(u, e). The (car, beam, piece)
        tensors are formed in place where they can be: fewer of them to keep in cache.
        """
        ax, ay = params[:2].sub(origin[:2]).unbind(0)
        ex, ey = params[2:].unbind(0)
        cross_ae = torch.addcmul(ax * ey, ay, ex, value=-1.0)
        inv = torch.addcmul(ux * ey, uy, ex, value=-1.0).reciprocal_()  # parallel: inf, no hit
        t_line = cross_ae * inv
        # A small tolerance at the ends, so that a beam through the joint of two pieces hits
        # one of them.
        lam = torch.addcmul(ax * uy, ay, ux, value=-1.0).mul_(inv)
        on_piece = lam.sub_(0.5).abs_().le_(0.5 + 1e-6)  # 0/1 in float64 (NaN: 0)
        # A parallel beam's inf or NaN t, not on the piece anyway, made finite for the blend.
        t_line = t_line.nan_to_num_(_MISS, _MISS, _MISS)
        return _hits(t_line, on_piece).amin(-1)

    @staticmethod
    def _arcs(params, origin, ux, uy) -> torch.Tensor:
        """Nearest hit (B, n_beams) on arc pieces; _MISS where none.

        |t u - c| = radius, t = b +- sqrt(b^2 - |c|^2 + r^2) with b = u . c. A root is on the
        arc if it lies on the arc's side of the chord: side * cross(e, t u - a) = -side (t denom
        + cross(e, a)) >= -tol, that is side * denom * t <= tol + side * cross(a, e). |c|^2 - r^2
        is formed in float64 because it cancels badly for large radii.
        """
        ax, ay, cx, cy = params[:4].sub(origin).unbind(0)
        ex, ey, minus_r2, side, tolerance = params[4:].unbind(0)
        cross_ae = torch.addcmul(ax * ey, ay, ex, value=-1.0)
        denom = torch.addcmul(ux * ey, uy, ex, value=-1.0)
        b = torch.addcmul(ux * cx, uy, cy)
        disc = torch.mul(b, b).sub_(torch.addcmul(minus_r2, cx, cx).addcmul_(cy, cy))
        root = disc.clamp(min=0.0)
        # A beam that misses the circle (disc < 0): both roots pushed far out of range (any disc
        # below -1e-15 m^2, under float64's resolution of b^2, gives a push above 1000 m).
        b.add_(disc.sub_(root), alpha=-1e18)
        root.sqrt_()
        side_denom = denom.mul_(side)
        limit = torch.addcmul(tolerance, side, cross_ae)
        best = None
        for t in (b - root, b.add_(root)):
            hit = _hits(t, torch.mul(side_denom, t).le_(limit))  # on the arc: 0/1 in float64
            best = hit if best is None else torch.minimum(best, hit)
        return best.amin(-1)


def _hits(t: torch.Tensor, on_edge: torch.Tensor) -> torch.Tensor:
    """``t`` where a root is on its edge piece (``on_edge`` 1.0, 0.0 elsewhere) and ahead of the
    car, _MISS elsewhere: as 0/1 masks in float and one blend, several times faster on CPU than
    comparisons into bool and ``torch.where`` (``t`` finite)."""
    ahead = torch.gt(t, _EPS, out=torch.empty_like(t))
    return torch.lerp(_miss_tensor(t), t, on_edge.mul_(ahead))


def _miss_tensor(like: torch.Tensor) -> torch.Tensor:
    """_MISS as a 0-dim tensor of ``like``'s dtype and device, kept."""
    key = (like.dtype, like.device)
    miss = _MISS_TENSORS.get(key)
    if miss is None:
        miss = _MISS_TENSORS[key] = torch.tensor(_MISS, dtype=like.dtype, device=like.device)
    return miss


_MISS_TENSORS: dict = {}


def _kind_windows(
    members: torch.Tensor, first: torch.Tensor, window: int
) -> tuple[torch.Tensor, int]:
    """For the pieces in ``members`` (P,) bool: per centre sample, the position (in the members'
    own order) of the first member in the sample's window of ``window`` pieces from ``first``,
    and the most members any window holds."""
    n_members = int(members.sum())
    # Members before each piece, over two laps (windows wrap past the last piece).
    doubled = torch.cat([members, members]).long()
    before = doubled.cumsum(0) - doubled
    start = before[first]
    if window >= len(members):  # every piece in every window
        return start % n_members, n_members
    most = int((before[first + window] - start).max())
    return start % n_members, min(most, n_members)
