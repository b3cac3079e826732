"""Camera: a forward view from the driver's seat, rendered in the track's theme for B cars at once.

A pinhole camera ``height_m`` above the road, looking along the car's heading, horizon at row
``horizon_row``. Every image is assembled from three layers, all batched tensor ops:

- ground: each pixel row below the horizon is a line on the road plane at a known depth. The
  track coordinates (s, d) of that line are computed exactly (:meth:`Track.project`) at a few
  control columns of control rows at most 1 m apart in depth, interpolated linearly in depth
  to the rows between them and across each row (a small matmul); each pixel's colour is then
  one lookup in a texture over (s, d): road, centre marking (none / dashed / solid), edge lines,
  striped kerbs, verge with mown stripes;
- sky: a vertical colour gradient and a skyline silhouette (mountains, city, forest, hills or
  dunes) with one landmark, fixed to world bearings, so it turns with the car: per column one
  lookup of the skyline's first row and colour, per pixel one comparison and one blend;
- roadside objects: the nearest objects ahead are projected and drawn as two-coloured upright
  boxes (trunk and crown, post and panel), nearest in front; only the columns they cover are
  touched.

Parts of the circuit other than the stretch the car is on are not drawn (the ground is classified
relative to the nearest stretch only). Output: uint8 (B, 3, size, size).

How it is made fast (CPU now, the same code on CUDA): everything that depends only on the camera
and the track (row depths, control-column offsets, the ground texture tiled along the track, the
skyline's first row and colour per bin) is computed once; a frame is a few passes over its
pixels, in float32 on colours packed as exact integers r + 256 g + 65536 b, laid out (rows,
cars, columns) so that the sky and the ground are each written straight into their block of
rows (the ground by one gather). On CPU, ``torch.where``, comparisons into bool and
mixed-dtype arithmetic cost 5-50x a same-dtype multiply-add per element, so the code uses none
of them per pixel: masks are comparisons into float32 (0/1) and blends. Each car's frame
depends only on its own pose: rendering a subset of the cars gives exactly their frames from a
full batch.
"""

from __future__ import annotations

import itertools
import math
import sys
from functools import partial

import numpy as np
import torch

from torchrl_srl.envs.constants import IMAGE_SIZE
from torchrl_srl.envs.procedural.themes import Theme
from torchrl_srl.envs.procedural.track import Track

_SKY_BINS = 1440  # skyline resolution: 0.25 degree
_TEX_S_M = 0.1  # ground texture resolution along the track
_TEX_D_M = 0.05  # ground texture resolution across the track
_OBJ_MIN_DEPTH_M = 4.0  # nearer objects are not drawn (keeps them in a band of rows)
_CONTROL_ROW_GAP_M = 1.0  # default largest depth gap between rows of exact track coordinates
# The ground texture is tiled along the track to cover points from _BEHIND_M behind the car's
# own distance s to _AHEAD_M ahead of it (farther points, far off the road at the sides of
# turns, take the texture's last row): no per-pixel modulo.
_BEHIND_M = 60.0
_AHEAD_M = 300.0
(
    _ROAD,
    _CENTRE,
    _EDGE,
    _KERB_A,
    _KERB_B,
    _VERGE_A,
    _VERGE_B,
    _SKYLINE,
    _LANDMARK,
    _OBJ_LOW,
    _OBJ_HIGH,
    _SKY0,
) = range(12)


class Camera:
    def __init__(
        self,
        track: Track,
        *,
        size: int = IMAGE_SIZE,
        fov_deg: float = 100.0,
        height_m: float = 2.0,
        horizon_row: int | None = None,
        control_columns: int = 5,
        control_row_gap_m: float = _CONTROL_ROW_GAP_M,
        view_distance_m: float = 90.0,
    ) -> None:
        if sys.byteorder != "little":
            raise RuntimeError("the camera packs colours assuming a little-endian machine")
        if not 10.0 <= fov_deg <= 150.0:
            raise ValueError(f"fov_deg must be in [10, 150], got {fov_deg!r}")
        self.track = track
        self.size = size
        self.horizon_row = horizon_row if horizon_row is not None else round(size * 0.4)
        if not 1 <= self.horizon_row < size:
            raise ValueError(f"horizon_row must be in [1, {size}), got {self.horizon_row!r}")
        self.height_m = height_m
        dev = track.device
        theme = track.theme
        self.focal_px = (size / 2) / math.tan(math.radians(fov_deg) / 2)
        # Ground rows (R of them) at their depths. Their track coordinates are computed exactly
        # at control points, interpolated linearly in depth between control rows (exact on
        # straights, where the coordinates are affine in depth along a pixel column; off by
        # gap^2 / (8 radius) in a curve: < 5 mm for the default 1 m gap and radii above 25 m;
        # a gap of 0 makes every row a control row) and linearly across a row between control
        # columns.
        rows = torch.arange(self.horizon_row, size, dtype=torch.float64) + 0.5 - self.horizon_row
        depth = self.focal_px * height_m / rows  # (R,), far to near
        if not control_row_gap_m >= 0:
            raise ValueError(f"control_row_gap_m must be >= 0, got {control_row_gap_m!r}")
        control_rows = _control_rows(depth.tolist(), control_row_gap_m)
        pairs, weights = _depth_interpolation(depth, control_rows)  # (2, R) each
        self._row_pairs = pairs.reshape(-1).to(dev)
        # Texture units (texels) folded in: plane 0 is s, plane 1 d; (plane, pair, R, 1, 1).
        scale = torch.tensor([1.0 / _TEX_S_M, 1.0 / _TEX_D_M], dtype=torch.float64)
        weights = scale.view(2, 1, 1) * weights
        self._row_weights = weights.view(2, 2, -1, 1, 1).to(dev, torch.float32)
        depth = depth[control_rows]
        # Control rows at their depths, control columns at their lateral offsets, shaped
        # (Rc, 1, C) to broadcast over the cars in dim 1.
        ctrl_x = torch.linspace(-size / 2, size / 2, control_columns, dtype=torch.float64)
        lateral = -ctrl_x.view(1, -1) * depth.view(-1, 1) / self.focal_px  # (Rc, C), + left
        self._depth = depth.view(-1, 1, 1).to(dev, torch.float32)
        self._lateral = lateral.unsqueeze(1).to(dev, torch.float32)
        # Centre-line samples from the car to each control row: the projection's starting guess.
        self._depth_steps = (
            torch.round(depth / track.spacing_m).view(-1, 1, 1).to(dev, torch.float32)
        )
        # Linear interpolation from control columns to pixel columns, as a (C, W) matrix.
        cols = (torch.arange(size, dtype=torch.float64) + 0.5) / size * (control_columns - 1)
        lo = cols.floor().long().clamp(max=control_columns - 2)
        frac = cols - lo
        interp = torch.zeros(control_columns, size, dtype=torch.float64)
        interp[lo, torch.arange(size)] = 1 - frac
        interp[lo + 1, torch.arange(size)] += frac
        self._interp = interp.to(dev, torch.float32)
        self._build_ground_texture(theme)
        # Per centre-line sample: the distance of the texture's first row, a whole number of
        # pattern periods at least _BEHIND_M behind the sample.
        behind = torch.arange(track.centre.shape[0], dtype=torch.float64) * track.spacing_m
        behind = torch.floor((behind - _BEHIND_M) / self._period_m) * self._period_m
        self._texture_base = behind.to(dev, torch.float32)
        self._build_sky(theme)
        self._build_objects(theme, view_distance_m)
        col_px = torch.arange(size, dtype=torch.float64) + 0.5 - size / 2
        self._col_px = col_px.to(dev, torch.float32)
        self._col_bearing = (-torch.atan(col_px / self.focal_px)).to(dev, torch.float64)
        # Objects closer than _OBJ_MIN_DEPTH_M are not drawn, so none reaches below this band of
        # rows, nor above it: their tops are highest at the nearest depth (at the farthest for
        # objects lower than the camera). Row numbers + 1, shaped (band, 1, 1).
        end = min(size, math.ceil(self.horizon_row + self.focal_px * height_m / _OBJ_MIN_DEPTH_M))
        reach = _OBJ_MIN_DEPTH_M if self._obj_top > 0 else view_distance_m
        highest_top = self.horizon_row - self._obj_top * self.focal_px / reach
        start = min(end, max(0, math.floor(highest_top - 0.5)))
        self._band = slice(start, end)
        rows = torch.arange(start + 1, end + 1, dtype=torch.float32, device=dev)
        self._band_rows = rows.view(1, -1, 1)
        # Row of an object's top, split and bottom, + 1: horizon - 0.5 + 1 + height * focal / depth.
        self._obj_row_offset = torch.tensor(self.horizon_row + 0.5, device=dev)
        # As 0-dim tensors: scalar-first arithmetic goes through a slower Python path.
        self._minus_focal_t = torch.tensor(-self.focal_px, device=dev)
        self._obj_high_t = torch.tensor(self._obj_high, device=dev)
        self._channel_shifts = torch.tensor([0, 8, 16], dtype=torch.int32, device=dev).view(3, 1, 1)
        self._work_cache: dict[torch.device, dict] = {}
        # Scratch tensors of a frame: shape, the car dim marked -1 (see _work).
        ground_pixels = (size - self.horizon_row) * size
        self._work_shapes = {
            "colour": ((size, -1, size), torch.float32),
            "image": ((-1, 3, size, size), torch.uint8),
            "ground": ((2, -1, ground_pixels), torch.float32),
        }

    # Precomputation -------------------------------------------------------------------------------
    def _build_ground_texture(self, theme: Theme) -> None:
        """Material of the road plane as a texture over (s, |d|).

        Rows are 0.1 m of s over the common period of the theme's dashes, kerbs and verge
        stripes, repeated to cover the stretch a frame sees (see _BEHIND_M); columns 5 cm of |d|
        out to the kerb's outer edge (the last column is the verge).
        """
        hw = self.track.half_width_m
        periods = [theme.dash_period_m, 2 * theme.kerb_length_m]
        if theme.verge_stripe_m > 0:
            periods.append(2 * theme.verge_stripe_m)
        self._period_m = _common_period(periods)
        n_s = round(self._period_m / _TEX_S_M)
        n_d = math.ceil((hw + theme.kerb_width_m) / _TEX_D_M) + 1
        s = (np.arange(n_s) + 0.5)[:, None] * _TEX_S_M
        d = (np.arange(n_d) + 0.5)[None, :] * _TEX_D_M
        dash_on = np.floor(s * 2 / theme.dash_period_m) % 2 == 0
        centre = {"none": False, "solid": True, "dashed": dash_on}[theme.centre_style]
        material = np.full((n_s, n_d), _ROAD)
        material = np.where((d < 0.12) & centre, _CENTRE, material)
        if theme.edge_line is not None:
            material = np.where((d > hw - 0.55) & (d < hw - 0.3), _EDGE, material)
        kerb_b = np.floor(s / theme.kerb_length_m) % 2 == 1
        material = np.where(d >= hw, np.where(kerb_b, _KERB_B, _KERB_A), material)
        verge_b = np.floor(s / theme.verge_stripe_m) % 2 == 1 if theme.verge_stripe_m > 0 else False
        material[:, -1:] = np.where(verge_b, _VERGE_B, _VERGE_A)
        tiled_rows = n_s + math.ceil((_BEHIND_M + _AHEAD_M) / _TEX_S_M)
        tiles = -(-tiled_rows // n_s)
        self._texture_material = np.tile(material, (tiles, 1))[:tiled_rows].reshape(-1)
        self._tex_cols = n_d
        self._tex_rows = tiled_rows

    def _build_sky(self, theme: Theme) -> None:
        dev = self.track.device
        rng = np.random.default_rng(sum(theme.skyline_colour) + int(theme.skyline_height_deg * 10))
        bearing = np.arange(_SKY_BINS) / _SKY_BINS * 2 * np.pi
        height_deg = _skyline_profile(theme.skyline, bearing, rng) * theme.skyline_height_deg
        material = np.full(_SKY_BINS, _SKYLINE)
        dist = np.angle(np.exp(1j * (bearing - np.radians(theme.landmark_bearing_deg))))
        landmark = np.abs(dist) < np.radians(theme.landmark_width_deg) / 2
        height_deg = np.where(
            landmark, np.maximum(height_deg, theme.landmark_height_deg), height_deg
        )
        material = np.where(landmark, _LANDMARK, material)
        rows_up = self.focal_px * np.tan(np.radians(height_deg))  # (bins,) skyline height
        # Sky gradient: one palette slot per sky row.
        sky_rows = self.horizon_row
        t = np.linspace(0.0, 1.0, sky_rows)[:, None]
        gradient = (1 - t) * np.array(theme.sky_top) + t * np.array(theme.sky_horizon)
        base = [
            theme.road,
            theme.centre_marking,
            theme.edge_line or theme.road,
            theme.kerb_a,
            theme.kerb_b,
            theme.verge_a,
            theme.verge_b,
            theme.skyline_colour,
            theme.landmark_colour,
            theme.objects.lower,
            theme.objects.upper,
        ]
        palette = np.concatenate([np.array(base, dtype=np.float64), gradient]).round()
        self.palette = torch.tensor(palette, dtype=torch.uint8, device=dev)  # (M, 3)
        # Each colour as one exact float32 integer r + 256 g + 65536 b (< 2^24): layers blend
        # with 0/1 weights in float arithmetic, and the low byte of the integer is red (the
        # channels are read out with shifts at the end).
        packed = palette @ np.array([1.0, 256.0, 65536.0])
        as_tensor = partial(torch.tensor, dtype=torch.float32, device=dev)
        self._texture = as_tensor(packed[self._texture_material])
        # Per skyline bin, its first skyline row (a row is skyline where the skyline rises above
        # the row's centre, from the horizon up) and its colour; per sky row, the gradient's
        # colour. A frame's sky is then one comparison and one blend per pixel.
        row_up = sky_rows - (np.arange(sky_rows) + 0.5)
        above = rows_up[None, :] > row_up[:, None]  # (sky rows, bins), True from a row down
        first_row = sky_rows - above.sum(0)
        self._sky_table = as_tensor(np.stack([first_row, packed[material]]))  # (2, bins)
        self._sky_gradient = as_tensor(packed[np.arange(sky_rows) + _SKY0]).view(-1, 1)
        self._sky_rows = torch.arange(sky_rows, dtype=torch.float32, device=dev).view(-1, 1)
        self._obj_low, self._obj_high = float(packed[_OBJ_LOW]), float(packed[_OBJ_HIGH])

    def _build_objects(self, theme: Theme, view_distance_m: float) -> None:
        track = self.track
        style = theme.objects
        s = track.objects_s.cpu().numpy()
        samples = track.centre[:, 5].cpu().numpy()
        n_obj = len(s)
        first = np.searchsorted(s, samples - 2.0, side="left") % n_obj
        first = torch.tensor(first, dtype=torch.long, device=track.device)
        per_metre = n_obj / track.length_m
        self._obj_count = min(n_obj, math.ceil(view_distance_m * per_metre) + 2)
        # Per centre sample, the ids of the objects that may be ahead of a car there, (N, K).
        self._obj_ids = first.unsqueeze(-1) + torch.arange(self._obj_count, device=track.device)
        # Wrapped copies of the first objects after the last: ids never need a modulo.
        self._obj_xy = torch.cat([track.objects_xy, track.objects_xy[: self._obj_count]])
        self._obj_half_width = style.width_m / 2
        self._obj_top = style.height_m - self.height_m
        self._obj_split = style.height_m * style.split - self.height_m
        heights = [-self._obj_top, -self._obj_split, self.height_m]
        self._obj_heights = torch.tensor(heights, device=track.device).view(3, 1)
        self._view_distance_m = view_distance_m

    # Rendering ----------------------------------------------------------------------------------
    def render(
        self, x: torch.Tensor, y: torch.Tensor, heading: torch.Tensor, index: torch.Tensor
    ) -> torch.Tensor:
        """uint8 images (B, 3, size, size) of cars at (x, y, heading), nearest centre-line sample
        ``index``."""
        n, h0 = x.shape[0], self.horizon_row
        work = self._work(n, x.device)
        cos_h, sin_h = torch.cos(heading), torch.sin(heading)
        # Packed colours, (rows, cars, columns): sky rows, then ground rows, each one block.
        colour = work["colour"]
        self._sky(heading, work, out=colour[:h0].view(h0, -1))
        self._ground(x, y, cos_h, sin_h, index, work, out=colour[h0:].view(-1))
        self._objects(colour[self._band], x, y, cos_h, sin_h, index, work)
        # The colours as int32, in place over their float32 (same size, element by element):
        # one buffer less to keep in cache.
        packed = colour.view(torch.int32).copy_(colour).transpose(0, 1).unsqueeze(1)
        image = work["image"]
        # All three channels in one broadcast shift (by 0, 8, 16); into uint8 keeps the low byte.
        torch.bitwise_right_shift(packed, self._channel_shifts, out=image)
        # A copy: written into a fresh tensor, the strided shifts run several times slower.
        return image.clone()

    def _work(self, n: int, device: torch.device) -> dict[str, torch.Tensor]:
        """Scratch tensors for ``n`` cars, kept between frames.

        Frame-sized temporaries are hundreds of kB to MBs; allocated afresh each frame they
        cost more in page faults than the arithmetic that fills them. One set of buffers per
        device, grown to the most cars rendered at once; fewer cars use the front of each
        (the env renders B cars, or B plus those it is about to restart). The views for each
        car count are kept too.
        """
        storage = self._work_cache.get(device)
        if storage is None or storage["capacity"] < n:
            capacity = max(n, 2 * storage["capacity"]) if storage is not None else n
            storage = {"capacity": capacity, "views": {}}
            for key, (shape, dtype) in self._work_shapes.items():
                elements = math.prod(capacity if d == -1 else d for d in shape)
                storage[key] = torch.empty(elements, dtype=dtype, device=device)
            self._work_cache[device] = storage
        views = storage["views"]
        work = views.get(n)
        if work is None:
            if len(views) >= 16:  # car counts seen lately (B, B + a few)
                views.pop(next(iter(views)))
            work = views[n] = {}
            for key, (shape, _) in self._work_shapes.items():
                shape = tuple(n if d == -1 else d for d in shape)
                work[key] = storage[key][: math.prod(shape)].view(shape)
        return work

    def _sky(self, heading: torch.Tensor, work: dict, out: torch.Tensor) -> None:
        bearing = heading.view(-1, 1) + self._col_bearing  # (B, W)
        bins = torch.remainder(bearing, 2 * math.pi).mul_(_SKY_BINS / (2 * math.pi))
        bins = bins.int().clamp_(max=_SKY_BINS - 1)  # truncation: the floor (bins >= 0)
        first_row, colour = self._sky_table.index_select(1, bins.view(-1)).unbind(0)
        # The skyline's rows as a 0/1 mask (a comparison into float32: ~10x faster on CPU than
        # into bool), over the front of the ground's buffer (not in use yet).
        mask = work["ground"].view(-1)[: out.numel()].view(out.shape)
        torch.ge(self._sky_rows, first_row.view(1, -1), out=mask)
        torch.lerp(self._sky_gradient, colour.view(1, -1), mask, out=out)

    def _ground(self, x, y, cos_h, sin_h, index, work, out: torch.Tensor) -> None:
        pose = torch.stack([x, y, cos_h, sin_h]).to(torch.float32).view(4, 1, -1, 1)
        x32, y32, cos_h, sin_h = pose.unbind(0)
        px = torch.addcmul(x32, self._lateral, sin_h, value=-1.0).addcmul_(self._depth, cos_h)
        py = torch.addcmul(y32, self._lateral, cos_h).addcmul_(self._depth, sin_h)  # (Rc, B, C)
        _, s_pt, d_pt, _ = self.track.project(
            px,
            py,
            index.view(1, -1, 1),
            self._depth_steps,
            iterations=1,
            with_index=False,
            with_heading=False,
        )
        # Texture coordinates at the control points: rows from a whole number of pattern
        # periods behind the car, so that the tiled texture needs no modulo.
        base = self._texture_base.index_select(0, index).view(1, -1, 1)
        controls = torch.stack([s_pt.sub_(base), d_pt])  # (2, Rc, B, C), metres
        # Into every ground row (R, in texels) from the two control rows around it, elementwise
        # (so that a car's frame does not depend on the others'), then across each row with one
        # 2-D matmul (a batched one over (R, B) would be many tiny products).
        n_rows = self._row_weights.shape[2]
        pairs = controls.index_select(1, self._row_pairs).view(2, 2, n_rows, *controls.shape[2:])
        at_rows = pairs.mul_(self._row_weights).sum(1)  # (2, R, B, C)
        ground = work["ground"]
        torch.mm(at_rows.view(-1, controls.shape[-1]), self._interp, out=ground.view(-1, self.size))
        rows, cols = ground.unbind(0)
        rows = rows.clamp_(0.0, self._tex_rows - 1)
        cols = cols.abs_().clamp_(max=self._tex_cols - 1)
        # Both as int32, each over its own float32 (same size, element by element): truncation
        # is their floor, both being >= 0. Then the texel index, in int32 too.
        rows = rows.view(torch.int32).copy_(rows)
        texel = cols.view(torch.int32).copy_(cols).add_(rows, alpha=self._tex_cols)
        torch.index_select(self._texture, 0, texel.view(-1), out=out)

    def _objects(self, band, x, y, cos_h, sin_h, index, work) -> None:
        """Draws the nearest roadside objects over ``band`` (rows, B, W), the rows they reach."""
        n = x.shape[0]
        ids = self._obj_ids.index_select(0, index)  # (B, K), padded table
        xy = self._obj_xy.index_select(0, ids.view(-1)).view(n, -1, 2)
        # In the car's frame, (B, K): depth ahead and lateral offset (+ left), by one rotation.
        rotation = torch.stack([cos_h, sin_h.neg(), sin_h, cos_h], -1).view(n, 2, 2)
        relative = torch.bmm(xy - torch.stack([x, y], -1).unsqueeze(1), rotation)
        depth, lateral = relative.to(torch.float32).unbind(-1)
        # Visible between _OBJ_MIN_DEPTH_M and the view distance (where clamping is a no-op).
        clamped = depth.clamp(_OBJ_MIN_DEPTH_M, self._view_distance_m)
        visible = clamped == depth
        minus_inv = torch.div(self._minus_focal_t, clamped)  # -focal / depth
        centre_col = lateral * minus_inv  # pixels from the image centre, + right
        half = minus_inv.mul_(-self._obj_half_width).mul_(visible)  # invisible: cover nothing
        # Per column, the depth of the nearest object covering it (B, K, W) -> (B, W): depth
        # where covered, depth + 1e9 elsewhere.
        uncovered = (self._col_px - centre_col.unsqueeze(-1)).abs_().gt_(half.unsqueeze(-1))
        near = torch.add(depth.unsqueeze(-1), uncovered, alpha=1e9).amin(dim=1).view(-1)
        # Only the covered columns are drawn (a fraction of the frame's): their band of rows is
        # gathered into a strip (rows, n), drawn over and written back.
        covered = (near < 1e8).nonzero().squeeze(-1)
        inv = torch.div(self.focal_px, near.index_select(0, covered))  # visible: > 4 m
        # First row (from 0) below each bound, + 1: a row r is below a bound b when
        # r + 0.5 > b, that is r + 1 >= floor(b + 0.5) + 1; each mask is then clamp(r + 1 -
        # first, 0, 1). Bounds of the top, the split and the bottom, (3, 1, n): horizon +
        # (-top, -split, height) * inv.
        first = torch.addcmul(self._obj_row_offset, self._obj_heights, inv).floor_().unsqueeze(1)
        below_top, below_split, below_bottom = torch.sub(self._band_rows, first).clamp_(0.0, 1.0)
        flat = band.view(band.shape[0], -1)
        strip = flat.index_select(1, covered)
        # The upper colour between top and split, the lower between split and bottom: one
        # blend towards their colour (both exact integers in float32) under the object's mask.
        colour = torch.add(self._obj_high_t, below_split, alpha=self._obj_low - self._obj_high)
        strip.lerp_(colour, below_top.sub_(below_bottom))
        # Written back by a scatter along an expanded (stride-0) index: ~3x faster on CPU than
        # index_copy_ along dim 1.
        flat.scatter_(1, covered.expand_as(strip), strip)


def _control_rows(depth: list[float], gap_m: float) -> list[int]:
    """Rows (of ``depth``, far to near) whose track coordinates are computed, the others
    interpolated: the first and last, and every row that leaves a gap in depth > ``gap_m``
    between the control rows around it otherwise."""
    chosen = [0]
    for row in range(1, len(depth) - 1):
        if depth[chosen[-1]] - depth[row + 1] > gap_m:
            chosen.append(row)
    return [*chosen, len(depth) - 1] if len(depth) > 1 else chosen


def _depth_interpolation(
    depth: torch.Tensor, control_rows: list[int]
) -> tuple[torch.Tensor, torch.Tensor]:
    """Each row (of ``depth``) linear in depth between the two control rows around it: the
    positions in ``control_rows`` of those two, (2, rows) long, and their weights, (2, rows)."""
    pairs = torch.zeros(2, len(depth), dtype=torch.long)
    weights = torch.zeros(2, len(depth), dtype=torch.float64)
    weights[0] = 1.0  # control rows: their own coordinates
    pairs[0] = pairs[1] = torch.tensor(
        [max(j for j, c in enumerate(control_rows) if c <= row) for row in range(len(depth))]
    )
    for j, (far, near) in enumerate(itertools.pairwise(control_rows)):
        for row in range(far + 1, near):
            w_far = float((depth[row] - depth[near]) / (depth[far] - depth[near]))
            pairs[:, row] = torch.tensor([j, j + 1])
            weights[:, row] = torch.tensor([w_far, 1.0 - w_far])
    return pairs, weights


def _common_period(periods: list[float]) -> float:
    """Smallest length that is a whole multiple of every period (on a 0.1 m grid)."""
    units = [max(1, round(p / _TEX_S_M)) for p in periods]
    common = 1
    for u in units:
        common = common * u // math.gcd(common, u)
    return min(common, 10_000) * _TEX_S_M


def _skyline_profile(kind: str, bearing: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Skyline height in units of the theme's skyline height, per bearing (periodic)."""
    n = len(bearing)
    if kind == "city":
        heights = np.zeros(n)
        start = 0
        while start < n:
            width = int(rng.integers(6, 40))
            heights[start : start + width] = rng.uniform(0.2, 1.0) if rng.random() < 0.8 else 0.05
            start += width
        return heights
    octaves = {"mountains": (3, 7, 15), "hills": (2, 4), "dunes": (3, 5), "forest": (40, 90, 160)}
    profile = np.zeros(n)
    for harmonic in octaves[kind]:
        phase = rng.uniform(0, 2 * np.pi)
        profile += np.sin(harmonic * bearing + phase) / np.sqrt(harmonic)
    profile = (profile - profile.min()) / (profile.max() - profile.min() + 1e-9)
    if kind == "mountains":
        profile = profile**1.5
    return 0.25 + 0.75 * profile
