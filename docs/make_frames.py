"""Render the README's strip of camera frames: one row per named track, cars on the centre line.

Run: ``PYTHONPATH=. python docs/make_frames.py`` (writes docs/images/procedural_tracks.png).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from matplotlib import image as mpimg

from torchrl_srl.envs.procedural import TRACK_NAMES, ProceduralRacingEnv

FRAMES_PER_TRACK = 5
SCALE = 3  # nearest-neighbour upscale of the 64x64 frames, for readability


def track_strip(name: str) -> np.ndarray:
    env = ProceduralRacingEnv(name, batch_size=FRAMES_PER_TRACK, pixels=True)
    distances = torch.arange(FRAMES_PER_TRACK, dtype=torch.float64) / FRAMES_PER_TRACK
    obs = env.place_cars(distances * env.track.length_m + 40.0)
    frames = obs["pixels"].permute(0, 2, 3, 1).numpy()  # (F, H, W, 3)
    gap = np.full((frames.shape[1], 2, 3), 255, dtype=np.uint8)
    row = np.concatenate([np.concatenate([f, gap], axis=1) for f in frames], axis=1)
    return row.repeat(SCALE, axis=0).repeat(SCALE, axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("docs/images/procedural_tracks.png"))
    args = parser.parse_args()
    rows = [track_strip(name) for name in TRACK_NAMES]
    gap = np.full((2 * SCALE, rows[0].shape[1], 3), 255, dtype=np.uint8)
    strip = np.concatenate([np.concatenate([r, gap], axis=0) for r in rows], axis=0)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    mpimg.imsave(args.out, strip)
    print(f"wrote {args.out} ({strip.shape[1]}x{strip.shape[0]}), rows: {', '.join(TRACK_NAMES)}")


if __name__ == "__main__":
    main()
