"""Save one camera frame of TorcsEnv(pixels=True) from each of the four TORCS tracks the recipes
train and test on, as the agent sees it (64x64 RGB, driver's-eye view), after the scripted
lane-keeping policy has driven ``--steps`` steps from the grid.

Run: ``PYTHONPATH=. python docs/make_torcs_frames.py`` (writes docs/images/torcs_<track>.png).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from matplotlib import image as mpimg

from torchrl_srl.envs.torcs import TorcsEnv
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy

#: The recipes' pool: train on g-track-1, test on the e-tracks (recipes/*_torcs.py).
TRACKS = ("g-track-1", "e-track-2", "e-track-3", "e-track-4")


def frame(track: str, steps: int):
    env = TorcsEnv(track, pixels=True)
    try:
        policy = LaneKeepingPolicy()
        td = env.reset()
        for _ in range(steps):
            td = env.step(policy(td))["next"]
        return td["pixels"].permute(1, 2, 0).numpy()
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for track in TRACKS:
        path = args.out / f"torcs_{track}.png"
        mpimg.imsave(path, frame(track, args.steps))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
