import math

import pytest
import torch

from torchrl_srl.envs import ACTION_TABLE, NUM_ACTIONS, TerminationRules, decode_action, reward
from torchrl_srl.envs.actions import validate_action
from torchrl_srl.envs.constants import NUM_TRACK_SENSORS, TRACK_SENSOR_ANGLES_DEG
from torchrl_srl.envs.normalisation import normalise_track
from torchrl_srl.envs.specs import make_action_spec, make_done_spec, make_observation_spec


def test_action_table_is_the_papers():
    assert ACTION_TABLE == (
        (-0.5, 0.2),
        (0.5, 0.2),
        (-0.2, 0.4),
        (0.2, 0.4),
        (0.0, 0.6),
        (0.0, -0.8),
    )
    steer, accel = decode_action(torch.tensor([5, 0]))
    assert steer.tolist() == [0.0, -0.5]
    assert accel.tolist() == pytest.approx([-0.8, 0.2])


def test_range_finders_cover_the_front_in_ten_degree_steps():
    assert NUM_TRACK_SENSORS == 19
    assert TRACK_SENSOR_ANGLES_DEG[0] == -90 and TRACK_SENSOR_ANGLES_DEG[-1] == 90


@pytest.mark.parametrize(
    ("speed", "angle", "pos", "expected"),
    [
        (10.0, 0.0, 0.0, 10.0),  # on the axis, centred: r = v
        (10.0, 0.0, 1.0, 0.0),  # at the edge: the distance term cancels the progress term
        (10.0, math.pi / 4, 0.0, 0.0),  # 45 degrees: cos - |sin| = 0
        (20.0, -math.pi / 6, -0.5, 20.0 * (math.cos(math.pi / 6) - 0.5 - 0.5)),
        (0.0, 1.0, 0.3, 0.0),  # standing still earns nothing
    ],
)
def test_reward_is_eq_12(speed, angle, pos, expected):
    r = reward(torch.tensor(speed), torch.tensor(angle), torch.tensor(pos))
    assert r.item() == pytest.approx(expected, abs=1e-5)


def test_termination_rules():
    rules = TerminationRules(grace_period_s=5.0, stop_speed_mps=0.5, max_episode_steps=100)
    angle = torch.tensor([0.0, 2.0, 0.0, 0.0, 0.0])
    speed = torch.tensor([10.0, 10.0, 0.1, 0.1, 10.0])
    elapsed = torch.tensor([10.0, 10.0, 10.0, 1.0, 10.0])
    lap = torch.tensor([False, False, False, False, True])
    assert rules.terminated(angle, speed, elapsed, lap).tolist() == [
        False,  # driving fine
        True,  # cos(2 rad) < 0: wrong way
        True,  # stopped after the grace period
        False,  # slow, but still inside the grace period
        True,  # lap complete
    ]
    assert rules.truncated(torch.tensor([99, 100])).tolist() == [False, True]
    assert not TerminationRules(max_episode_steps=None).truncated(torch.tensor([10**9])).any()


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_termination_rules_reject_bad_step_limit(bad):
    with pytest.raises(ValueError, match="max_episode_steps"):
        TerminationRules(max_episode_steps=bad)


def test_validate_action_accepts_indices_and_names_bad_values():
    assert validate_action(torch.tensor([[1], [2]]), (2,)).tolist() == [1, 2]
    with pytest.raises(ValueError, match=r"out of range: \[6\]"):
        validate_action(torch.tensor([0, 6]), (2,))
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        validate_action(torch.tensor([0, 1, 2]), (2,))
    with pytest.raises(ValueError, match="one-hot"):
        validate_action(torch.zeros(2, NUM_ACTIONS), (2,))


def test_specs_have_batch_and_feature_shapes():
    obs = make_observation_spec((4,))
    assert obs["pixels"].shape == (4, 3, 64, 64) and obs["pixels"].dtype == torch.uint8
    assert obs["track"].shape == (4, 19)
    assert obs["car"].shape == (4, 5)
    assert obs["state", "curvature_ahead"].shape[0] == 4
    assert make_action_spec((4,)).shape == (4,)
    assert set(make_done_spec((4,)).keys()) == {"done", "terminated", "truncated"}
    assert "pixels" not in make_observation_spec((1,), pixels=False).keys()


def test_track_normalisation_keeps_off_track_distinct():
    track = torch.tensor([200.0, 100.0, -1.0])
    assert normalise_track(track).tolist() == [1.0, 0.5, -1.0]
