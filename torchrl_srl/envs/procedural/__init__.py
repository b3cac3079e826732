"""The procedural racing stand-in: batched, all-torch, with the paper's three sensors.

Split by concern: :mod:`.track` (geometry and TORCS track files), :mod:`.themes` (what each track
looks like), :mod:`.dynamics` (the car), :mod:`.sensors` (range finders), :mod:`.camera` (pixels),
:mod:`.env` (the TorchRL ``EnvBase``) and :mod:`.gym_api` (the single-car gymnasium face).
"""

from torchrl_srl.envs.procedural.dynamics import CarParams
from torchrl_srl.envs.procedural.env import ProceduralRacingEnv
from torchrl_srl.envs.procedural.gym_api import GYM_ID, ProceduralRacingGymEnv, register_gym
from torchrl_srl.envs.procedural.themes import Theme, random_theme
from torchrl_srl.envs.procedural.track import (
    TRACK_NAMES,
    LayoutParams,
    Segment,
    Track,
    TrackLayout,
    generate_layout,
    load_torcs_layout,
    make_track,
)

__all__ = [
    "GYM_ID",
    "TRACK_NAMES",
    "CarParams",
    "LayoutParams",
    "ProceduralRacingEnv",
    "ProceduralRacingGymEnv",
    "Segment",
    "Theme",
    "Track",
    "TrackLayout",
    "generate_layout",
    "load_torcs_layout",
    "make_track",
    "random_theme",
    "register_gym",
]

register_gym()
