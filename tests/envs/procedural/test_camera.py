"""The driver's-seat camera: where the road appears in the image."""

import pytest
import torch

from torchrl_srl.envs.procedural import ProceduralRacingEnv, Track
from torchrl_srl.envs.procedural.camera import Camera
from torchrl_srl.envs.procedural.themes import NAMED_THEMES

ROAD_SLOTS = (0, 1, 2)  # road, centre marking, edge line in the camera's palette


def _road_columns(env, obs, row):
    palette = env.camera.palette  # (M, 3)
    pixels = obs["pixels"][0, :, row].t()  # (W, 3)
    road = torch.zeros(pixels.shape[0], dtype=torch.bool)
    for slot in ROAD_SLOTS:
        road |= (pixels == palette[slot]).all(-1)
    return road.nonzero().flatten()


@pytest.fixture
def camera_env(stadium):
    track = Track(stadium, NAMED_THEMES["track1"], torch.device("cpu"))
    return ProceduralRacingEnv(track, batch_size=1, pixels=True)


def test_road_is_centred_when_the_car_is_on_the_centre_line(camera_env):
    obs = camera_env.place_cars(50.0)  # on the first straight, pointing along it
    horizon = camera_env.camera.horizon_row
    checked = 0
    for row in range(horizon + 2, 64):
        cols = _road_columns(camera_env, obs, row)
        if cols.numel() == 0 or cols[0] == 0 or cols[-1] == 63:
            continue  # edges outside the image
        assert (cols[0] + cols[-1]).item() / 2 == pytest.approx(31.5, abs=0.5), row
        checked += 1
    assert checked >= 3
    # The bottom rows are all road: the road is wider than the view close to the car.
    assert _road_columns(camera_env, obs, 63).numel() == 64


def test_road_shifts_right_in_the_image_when_the_car_is_left_of_centre(camera_env):
    horizon = camera_env.camera.horizon_row
    obs = camera_env.place_cars(50.0, track_pos=0.5)
    row = horizon + 3
    cols = _road_columns(camera_env, obs, row)
    assert (cols[0] + cols[-1]).item() / 2 > 33.0


def test_frames_differ_between_tracks_and_along_a_track():
    frames = []
    for name in ("track1", "track2"):
        env = ProceduralRacingEnv(name, batch_size=2, pixels=True)
        frames.append(env.place_cars(torch.tensor([30.0, 600.0]))["pixels"])
    a, b = frames
    assert not torch.equal(a[0], a[1])  # a different place on the same track
    # Another track's theme changes most of the image.
    assert (a[0] != b[0]).any(0).float().mean().item() > 0.5


def test_a_car_frame_does_not_depend_on_the_other_cars_rendered_with_it():
    # Partial resets render only the reset cars: their frames must be those of a full batch.
    env = ProceduralRacingEnv("track3", batch_size=5, pixels=True)
    obs = env.place_cars(
        torch.tensor([10.0, 300.0, 700.0, 1200.0, 1500.0], dtype=torch.float64),
        track_pos=torch.tensor([0.0, 0.5, -0.8, 1.3, 0.2], dtype=torch.float64),
        angle=torch.tensor([0.0, 0.3, -0.2, 0.1, 1.0], dtype=torch.float64),
    )
    car, index = env._car, env._index
    for ids in (torch.tensor([3]), torch.tensor([0, 4]), torch.tensor([4, 1, 2])):
        frames = env.camera.render(car.x[ids], car.y[ids], car.heading[ids], index[ids])
        assert torch.equal(frames, obs["pixels"][ids])
    # Kept scratch space does not carry over between batch sizes, growing or shrinking (the env
    # renders B cars plus the ones it is about to restart).
    twice = [torch.cat([t, t]) for t in (car.x, car.y, car.heading, index)]
    assert torch.equal(env.camera.render(*twice), torch.cat([obs["pixels"]] * 2))
    again = env.camera.render(car.x, car.y, car.heading, index)
    assert torch.equal(again, obs["pixels"])


def test_ground_rows_between_control_rows_match_an_exact_projection_of_every_row(stadium):
    # The camera projects a subset of its ground rows onto the track and interpolates the rest
    # linearly in depth: exact on a straight, a few mm off in a curve (radius 100 m here).
    track = Track(stadium, NAMED_THEMES["track1"], torch.device("cpu"))
    env = ProceduralRacingEnv(track, batch_size=16, pixels=True)
    every_row = Camera(track, control_row_gap_m=0.0)
    assert every_row._depth.numel() > env.camera._depth.numel()  # fewer rows projected
    on_straight = torch.linspace(20.0, 250.0, 8)  # the view (~110 m) stays on the straight
    in_curve = torch.linspace(420.0, 700.0, 8)
    obs = env.place_cars(
        torch.cat([on_straight, in_curve]).double(),
        track_pos=torch.linspace(-0.9, 0.9, 16).double(),
        angle=torch.linspace(-0.4, 0.4, 16).double(),
    )
    car, index = env._car, env._index
    exact = every_row.render(car.x, car.y, car.heading, index)
    differs = (exact != obs["pixels"]).any(1)  # (B, H, W)
    assert differs[:8].sum() <= 2  # float32 rounding at a texel's edge, at most
    assert 0 < differs[8:].float().mean() < 1e-3
    with pytest.raises(ValueError, match="control_row_gap_m"):
        Camera(track, control_row_gap_m=-1.0)
