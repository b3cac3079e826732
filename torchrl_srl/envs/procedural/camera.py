"""Camera: a forward view from the driver's seat, rendered in the track's theme for B cars at once.

A pinhole camera ``height_m`` above the road, looking along the car's heading, horizon at row
``horizon_row``. Every image is assembled from three layers, all batched tensor ops:

- ground: each pixel row below the horizon is a line on the road plane at a known depth. The
  track coordinates (s, d) of that line are computed exactly (:meth:`Track.project`) at a few
  control columns and interpolated across the row (a small matmul); each pixel's material then
  follows from (s, d): road, centre marking (none / dashed / solid), edge lines, striped kerbs,
  verge with mown stripes;
- sky: a vertical colour gradient and a skyline silhouette (mountains, city, forest, hills or
  dunes) with one landmark, fixed to world bearings, so it turns with the car;
- roadside objects: the nearest objects ahead are projected and drawn as two-coloured upright
  boxes (trunk and crown, post and panel), nearest in front.

Parts of the circuit other than the stretch the car is on are not drawn (the ground is classified
relative to the nearest stretch only). Output: uint8 (B, 3, size, size).
"""

from __future__ import annotations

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
        control_columns: int = 9,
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
        # Ground rows: depth per row; control columns: lateral offset per (row, control).
        rows = torch.arange(self.horizon_row, size, dtype=torch.float64) + 0.5 - self.horizon_row
        depth = self.focal_px * height_m / rows  # (R,)
        ctrl_x = torch.linspace(-size / 2, size / 2, control_columns, dtype=torch.float64)
        lateral = -ctrl_x.view(1, -1) * depth.view(-1, 1) / self.focal_px  # (R, C), + left
        self._depth = depth.view(-1, 1).expand_as(lateral).to(dev, torch.float32)
        self._lateral = lateral.to(dev, torch.float32)
        # Centre-line samples from the car to each row: the projection's starting guess.
        self._depth_steps = torch.round(depth / track.spacing_m).view(-1, 1).to(dev, torch.float32)
        # Linear interpolation from control columns to pixel columns, as a (C, W) matrix.
        cols = (torch.arange(size, dtype=torch.float64) + 0.5) / size * (control_columns - 1)
        lo = cols.floor().long().clamp(max=control_columns - 2)
        frac = cols - lo
        interp = torch.zeros(control_columns, size, dtype=torch.float64)
        interp[lo, torch.arange(size)] = 1 - frac
        interp[lo + 1, torch.arange(size)] += frac
        self._interp = interp.to(dev, torch.float32)
        self._build_ground_texture(theme)
        self._build_sky(theme)
        self._build_objects(theme, view_distance_m)
        col_px = torch.arange(size, dtype=torch.float64) + 0.5 - size / 2
        self._col_px = col_px.to(dev, torch.float32)
        self._col_bearing = (-torch.atan(col_px / self.focal_px)).to(dev, torch.float64)
        # Objects closer than _OBJ_MIN_DEPTH_M are not drawn, so none reaches below this row.
        band = min(size, math.ceil(self.horizon_row + self.focal_px * height_m / _OBJ_MIN_DEPTH_M))
        row_px = torch.arange(band, dtype=torch.float32, device=dev) + 0.5
        self._row_px = row_px.view(-1, 1)

    # Precomputation -------------------------------------------------------------------------------
    def _build_ground_texture(self, theme: Theme) -> None:
        """Material of the road plane as a texture over (s within one pattern period, |d|).

        One lookup per pixel replaces a chain of comparisons: rows are 0.1 m of s over the
        common period of the theme's dashes, kerbs and verge stripes, columns 5 cm of |d| out to
        the kerb's outer edge (the last column is the verge).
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
        self._texture_material = material.reshape(-1)  # packed into colours in _build_sky
        self._tex_cols = n_d
        self._tex_rows = n_s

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
        rows_up = self.focal_px * np.tan(np.radians(height_deg))
        self._sky_height = torch.tensor(rows_up, dtype=torch.float32, device=dev)
        sky_material = material
        # Sky gradient: one palette slot per sky row.
        sky_rows = self.horizon_row
        t = np.linspace(0.0, 1.0, sky_rows)[:, None]
        gradient = (1 - t) * np.array(theme.sky_top) + t * np.array(theme.sky_horizon)
        sky_row_material = np.arange(sky_rows)[:, None] + _SKY0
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
        # with 0/1 steps in float arithmetic, and the bytes of the int32 image are R, G, B, 0
        # (little-endian, checked in __init__), so no palette lookup is needed at the end.
        packed = palette @ np.array([1.0, 256.0, 65536.0])
        as_tensor = partial(torch.tensor, dtype=torch.float32, device=dev)
        self._texture = as_tensor(packed[self._texture_material])
        self._sky_colour = as_tensor(packed[sky_material])
        self._sky_row_colour = as_tensor(packed[sky_row_material])
        self._obj_low, self._obj_high = float(packed[_OBJ_LOW]), float(packed[_OBJ_HIGH])
        rows_up = self.horizon_row - (torch.arange(sky_rows, device=dev, dtype=torch.float32) + 0.5)
        self._row_up = rows_up.view(-1, 1)

    def _build_objects(self, theme: Theme, view_distance_m: float) -> None:
        track = self.track
        style = theme.objects
        s = track.objects_s.cpu().numpy()
        samples = track.centre[:, 5].cpu().numpy()
        n_obj = len(s)
        first = np.searchsorted(s, samples - 2.0, side="left") % n_obj
        self._obj_first = torch.tensor(first, dtype=torch.long, device=track.device)
        per_metre = n_obj / track.length_m
        self._obj_count = min(n_obj, math.ceil(view_distance_m * per_metre) + 2)
        self._obj_offsets = torch.arange(self._obj_count, device=track.device)
        # Wrapped copies of the first objects after the last: ids never need a modulo.
        self._obj_xy = torch.cat([track.objects_xy, track.objects_xy[: self._obj_count]])
        self._obj_half_width = style.width_m / 2
        self._obj_top = style.height_m - self.height_m
        self._obj_split = style.height_m * style.split - self.height_m
        self._view_distance_m = view_distance_m

    # Rendering ----------------------------------------------------------------------------------
    def render(
        self, x: torch.Tensor, y: torch.Tensor, heading: torch.Tensor, index: torch.Tensor
    ) -> torch.Tensor:
        """uint8 images (B, 3, size, size) of cars at (x, y, heading), nearest centre-line sample
        ``index``.

        Written with arithmetic only: on CPU, ``torch.where`` and comparisons cost 5-50x a
        multiply-add per element, so steps are ``clamp(sign(a - b), 0)`` and layers are blended
        as ``base + step * (top - base)`` on colours packed into exact float32 integers.
        """
        cos_h, sin_h = torch.cos(heading), torch.sin(heading)
        sky = self._sky(heading)
        ground = self._ground(x, y, cos_h, sin_h, index)
        colour = self._objects(torch.cat([sky, ground], dim=1), x, y, cos_h, sin_h, index)
        rgb0 = colour.int().view(torch.uint8).view(*colour.shape, 4)
        return rgb0[..., :3].permute(0, 3, 1, 2).contiguous()

    def _ground(self, x, y, cos_h, sin_h, index) -> torch.Tensor:
        f32 = torch.float32
        cos_h, sin_h = cos_h.to(f32).view(-1, 1, 1), sin_h.to(f32).view(-1, 1, 1)
        x32, y32 = x.to(f32).view(-1, 1, 1), y.to(f32).view(-1, 1, 1)
        px = x32 + self._depth * cos_h - self._lateral * sin_h
        py = y32 + self._depth * sin_h + self._lateral * cos_h
        hint = index.view(-1, 1, 1)
        _, s_pt, d_pt, _ = self.track.project(
            px, py, hint, self._depth_steps, iterations=2, with_index=False
        )
        s_d = torch.stack([s_pt, d_pt], dim=-2) @ self._interp  # (B, R, 2, W)
        s_pix, d_pix = s_d.unbind(-2)
        phase = s_pix * (1.0 / self._period_m)
        row = (phase - torch.floor(phase)).mul_(self._tex_rows).floor_()
        row = row.clamp_(max=self._tex_rows - 1)  # phase may round up to exactly 1
        col = d_pix.abs().mul_(1.0 / _TEX_D_M).clamp_(max=self._tex_cols - 1).floor_()
        texel = row.mul_(self._tex_cols).add_(col).int()
        return self._texture.index_select(0, texel.view(-1)).view(texel.shape)

    def _sky(self, heading) -> torch.Tensor:
        bearing = heading.view(-1, 1) + self._col_bearing  # (B, W)
        bins = torch.floor(torch.remainder(bearing, 2 * math.pi) * (_SKY_BINS / (2 * math.pi)))
        bins = bins.long().clamp_(max=_SKY_BINS - 1)
        height = self._sky_height[bins].unsqueeze(1)  # (B, 1, W) rows above the horizon
        skyline = self._sky_colour[bins].unsqueeze(1)
        above = torch.sign(height - self._row_up).clamp_(min=0.0)  # (B, rows, W)
        return torch.addcmul(self._sky_row_colour, above, skyline - self._sky_row_colour)

    def _objects(self, colour, x, y, cos_h, sin_h, index) -> torch.Tensor:
        ids = self._obj_first[index].unsqueeze(-1) + self._obj_offsets  # (B, K), padded table
        xy = self._obj_xy.index_select(0, ids.view(-1)).view(*ids.shape, 2)
        rx, ry = xy[..., 0] - x.unsqueeze(-1), xy[..., 1] - y.unsqueeze(-1)
        cos_h, sin_h = cos_h.unsqueeze(-1), sin_h.unsqueeze(-1)
        depth = (rx * cos_h + ry * sin_h).to(torch.float32)
        lateral = (ry * cos_h - rx * sin_h).to(torch.float32)
        visible = (depth > _OBJ_MIN_DEPTH_M) & (depth < self._view_distance_m)
        inv_depth = self.focal_px / depth.clamp(min=_OBJ_MIN_DEPTH_M)
        centre_col = -lateral * inv_depth  # pixels from the image centre, + right
        half = self._obj_half_width * inv_depth
        # Per column, the nearest object covering it (B, K, W) -> (B, W).
        covers = (self._col_px - centre_col.unsqueeze(-1)).abs() < half.unsqueeze(-1)
        covers &= visible.unsqueeze(-1)
        near = (depth.unsqueeze(-1) + (~covers) * 1e9).min(dim=1)
        inv = inv_depth.gather(1, near.indices)
        missing = (near.values > 1e8) * 1e6  # push the span of uncovered columns off-image
        # Row bounds of each column's object.
        top = (self.horizon_row - self._obj_top * inv + missing).unsqueeze(1)
        split = (self.horizon_row - self._obj_split * inv + missing).unsqueeze(1)
        bottom = (self.horizon_row + self.height_m * inv + missing).unsqueeze(1)
        rows = self._row_px  # (band, 1): objects never reach below the band
        band = colour[:, : rows.shape[0]]
        below_top = torch.sign(rows - top).clamp_(min=0.0)
        below_split = torch.sign(rows - split).clamp_(min=0.0)
        below_bottom = torch.sign(rows - bottom).clamp_(min=0.0)
        # Above top: unchanged; top..split: upper part; split..bottom: lower part; below: unchanged.
        out = torch.addcmul(band, below_top, self._obj_high - band)
        out.add_(below_split, alpha=self._obj_low - self._obj_high)
        out.addcmul_(below_bottom, band - self._obj_low)
        colour[:, : rows.shape[0]] = out
        return colour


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
