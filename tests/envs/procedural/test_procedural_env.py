"""ProceduralRacingEnv as a TorchRL env: specs, reward, termination, seeding, resets, actions."""

import math

import pytest
import torch
from tensordict import TensorDict, is_tensor_collection
from torchrl.envs import EnvBase
from torchrl.envs.utils import _StepMDP, check_env_specs

from torchrl_srl.envs import ProceduralRacingEnv, TerminationRules
from torchrl_srl.envs.constants import (
    ANGLE_KEY,
    CURVATURE_LOOKAHEAD_M,
    DISTANCE_KEY,
    SPEED_KEY,
    TRACK_POS_KEY,
)

ACCELERATE, BRAKE = 4, 5  # (0, 0.6) and (0, -0.8) in the paper's table


def _act(env, action):
    td = TensorDict(
        action=torch.as_tensor(action).expand(env.batch_size).clone(), batch_size=env.batch_size
    )
    return env.step(td)["next"]


@pytest.mark.parametrize("batch_size", [1, 3])
@pytest.mark.parametrize("pixels", [True, False])
def test_check_env_specs_passes(batch_size, pixels):
    env = ProceduralRacingEnv("track2", batch_size=batch_size, pixels=pixels)
    check_env_specs(env, seed=0)
    assert ("pixels" in env.observation_spec.keys()) == pixels


def test_observation_layout():
    env = ProceduralRacingEnv("track1", batch_size=2)
    obs = env.reset()
    assert obs["pixels"].shape == (2, 3, 64, 64) and obs["pixels"].dtype == torch.uint8
    assert obs["track"].shape == (2, 19) and obs["car"].shape == (2, 5)
    assert obs["state", "curvature_ahead"].shape == (2, len(CURVATURE_LOOKAHEAD_M))


def test_reward_is_eq_12_of_the_hand_set_state(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=3, pixels=False, frame_skip=1)
    env.place_cars(
        100.0,
        track_pos=torch.tensor([0.0, 0.5, -0.3]),
        angle=torch.tensor([0.0, 0.2, -0.4]),
        speed_mps=20.0,
    )
    nxt = _act(env, ACCELERATE)
    # One 0.02 s step moves the state only slightly from what was set ...
    assert nxt[SPEED_KEY].flatten().tolist() == pytest.approx([20.0] * 3, abs=0.2)
    assert nxt[TRACK_POS_KEY].flatten().tolist() == pytest.approx([0.0, 0.5, -0.3], abs=0.05)
    assert nxt[ANGLE_KEY].flatten().tolist() == pytest.approx([0.0, 0.2, -0.4], abs=0.02)
    # ... and the reward is eq. (12) of the state it reports.
    v, a, d = nxt[SPEED_KEY], nxt[ANGLE_KEY], nxt[TRACK_POS_KEY]
    expected = v * (torch.cos(a) - torch.sin(a).abs() - d.abs())
    torch.testing.assert_close(nxt["reward"], expected, rtol=1e-5, atol=1e-4)
    assert nxt["reward"][0].item() == pytest.approx(20.0, abs=0.3)  # centred, aligned: r = v


def test_pointing_the_wrong_way_terminates(stadium):
    env = ProceduralRacingEnv(stadium, batch_size=2, pixels=False)
    env.place_cars(100.0, angle=torch.tensor([0.0, math.radians(100)]), speed_mps=10.0)
    nxt = _act(env, ACCELERATE)
    assert nxt["terminated"].flatten().tolist() == [False, True]
    assert nxt["done"].flatten().tolist() == [False, True]


def test_stopping_after_the_grace_period_terminates(stadium):
    rules = TerminationRules(grace_period_s=0.5, stop_speed_mps=0.5, max_episode_steps=None)
    env = ProceduralRacingEnv(stadium, batch_size=2, pixels=False, rules=rules)
    env.place_cars(100.0, speed_mps=0.0)
    flags = []
    for _ in range(7):  # 0.1 s per step: the grace period ends after step 5
        flags.append(_act(env, torch.tensor([BRAKE, ACCELERATE]))["terminated"].flatten().tolist())
    assert [f[0] for f in flags] == [False] * 5 + [True] * 2  # standing still
    assert not any(f[1] for f in flags)  # driving off


def test_a_barrier_beyond_the_run_off_stops_a_car_leaving_the_road(stadium):
    rules = TerminationRules(grace_period_s=0.0, stop_speed_mps=0.5, max_episode_steps=None)
    env = ProceduralRacingEnv(stadium, batch_size=2, pixels=False, rules=rules, runoff_m=3.0)
    # On the first straight, car 0 heads 60 degrees off to the left at 20 m/s; car 1 drives on.
    env.place_cars(100.0, angle=torch.tensor([math.radians(60), 0.0]), speed_mps=20.0)
    barrier = 1.0 + 3.0 / env.track.half_width_m
    for _ in range(20):
        nxt = _act(env, ACCELERATE)
        track_pos = nxt["state", "track_pos"].flatten()
        assert track_pos.abs().max().item() <= barrier + 1e-6
        if nxt["terminated"][0]:
            break
    assert track_pos[0].item() == pytest.approx(barrier, abs=1e-4)  # stopped on the barrier line
    assert nxt["state", "speed_mps"][0].item() == 0.0
    assert nxt["terminated"].flatten().tolist() == [True, False]


def test_completing_a_lap_terminates(ring):
    env = ProceduralRacingEnv(ring, batch_size=1, pixels=False)
    obs = env.place_cars(0.0)
    travelled = 0.0
    for _ in range(400):
        # A slow lane keeper on the ground truth, from the paper's six actions.
        d, a = obs["state", "track_pos"].item(), obs["state", "angle"].item()
        error = d + 2 * a  # > 0: left of the line or pointing left
        if obs["state", "speed_mps"].item() > 12.0:
            action = 5  # brake
        elif error < -0.1:
            action = 1  # (0.5, 0.2): hard left
        else:
            action = 3 if error < 0.05 else 2  # (+-0.2, 0.4)
        obs = _act(env, action)
        travelled += obs["state", "speed_mps"].item() * env.dt_s
        if obs["terminated"].item():
            break
    assert obs["terminated"].item(), "no lap completed in 40 s on a 314 m ring"
    assert obs["state", "speed_mps"].item() > 5.0  # ended by the lap, not by stopping
    assert math.cos(obs["state", "angle"].item()) > 0  # nor by pointing the wrong way
    assert travelled == pytest.approx(ring.length_m, rel=0.05)
    assert obs[DISTANCE_KEY].item() < 20.0  # just past the start line


def test_step_limit_truncates():
    env = ProceduralRacingEnv(
        "track1", batch_size=2, pixels=False, rules=TerminationRules(max_episode_steps=3)
    )
    env.reset()
    flags = [_act(env, ACCELERATE)["truncated"].flatten().tolist() for _ in range(3)]
    assert flags == [[False, False], [False, False], [True, True]]


def test_same_seed_same_rollout_different_seed_different_start():
    def rollout(seed):
        env = ProceduralRacingEnv("track3", batch_size=2, pixels=True)
        env.set_seed(seed)
        obs = env.reset()
        actions = torch.tensor([[4, 1], [0, 3], [5, 4]])
        steps = [_act(env, a) for a in actions]
        return obs, steps

    (obs_a, steps_a), (obs_b, steps_b) = rollout(7), rollout(7)
    assert (obs_a == obs_b).all()
    for a, b in zip(steps_a, steps_b, strict=True):
        assert (a == b).all()
    obs_c, _ = rollout(8)
    assert not torch.equal(obs_a["state", "track_pos"], obs_c["state", "track_pos"])


def test_partial_reset_touches_only_the_cars_being_reset():
    env = ProceduralRacingEnv("track4", batch_size=4, pixels=True)
    env.set_seed(0)
    td = env.reset()
    for _ in range(20):
        td["action"] = torch.tensor([4, 4, 2, 3])
        td = env.step(td)["next"]
    observed = ("pixels", "track", "car", "state")
    before = td.select(*observed).clone()
    mask = torch.tensor([[True], [False], [True], [False]])
    # As in a rollout, the reset input carries the last observation (TorchRL keeps it for the
    # cars not being reset) and the "_reset" mask.
    after = env.reset(td.clone().set("_reset", mask)).select(*observed)
    for i in (1, 3):  # untouched
        assert (after[i] == before[i]).all()
    for i in (0, 2):  # back on the start line, standing
        distance = after[DISTANCE_KEY][i].item()
        assert min(distance, env.track.length_m - distance) < 1.0
        assert after[SPEED_KEY][i].item() == 0.0
        assert before[SPEED_KEY][i].item() > 5.0
    # The reset cars look exactly like cars freshly reset from the same seed (the second draw).
    twin = ProceduralRacingEnv("track4", batch_size=4, pixels=True)
    twin.set_seed(0)
    twin.reset()
    fresh = twin.reset().select(*observed)
    for i in (0, 2):
        assert (after[i] == fresh[i]).all()
    # The untouched cars keep driving from where they were.
    td = after.clone()
    td["action"] = torch.tensor([4, 4, 4, 4])
    nxt = env.step(td)["next"]
    assert (nxt[DISTANCE_KEY][1] > before[DISTANCE_KEY][1]).item()
    assert nxt[SPEED_KEY][1].item() > before[SPEED_KEY][1].item() > 5.0


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (torch.tensor([0, 6]), r"out of range: \[6\]"),
        (torch.tensor([-1, 0]), r"out of range: \[-1\]"),
        (torch.tensor([0, 1, 2]), r"shape \(2,\)"),
        (torch.tensor([0.0, 1.0]), "integer indices"),
    ],
)
def test_bad_actions_are_rejected_with_the_value(action, message):
    env, clean = (ProceduralRacingEnv("track1", batch_size=2, pixels=False) for _ in range(2))
    for e in (env, clean):
        e.set_seed(5)
        e.reset()
    # Bypass the spec's own projection: the env's boundary check must catch it.
    with pytest.raises(ValueError, match=message):
        env._step(TensorDict(action=action, batch_size=[]))
    # ... before anything changed: the next step is the one an env that never saw it takes.
    good = TensorDict(action=torch.tensor([4, 1]), batch_size=[2])
    after, expected = env._step(good.clone()), clean._step(good.clone())
    assert set(after.keys(True, True)) == set(expected.keys(True, True))
    for key in expected.keys(True, True):
        assert torch.equal(after[key], expected[key]), key


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"batch_size": 0}, "batch_size"),
        ({"batch_size": (2, 3)}, "batch_size"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"track": "nowhere"}, "unknown track 'nowhere'"),
        ({"runoff_m": -1.0}, "runoff_m"),
    ],
)
def test_bad_constructor_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ProceduralRacingEnv(**{"track": "track1", **kwargs})


def test_frame_skip_sets_the_control_period(stadium):
    # frame_skip is implemented by the env (one step integrates frame_skip robot periods); EnvBase
    # must not wrap it in a FrameSkipTransform that repeats the whole step.
    env = ProceduralRacingEnv(stadium, batch_size=1, pixels=False, frame_skip=5)
    assert type(env) is ProceduralRacingEnv and env.dt_s == pytest.approx(0.1)
    env.place_cars(100.0, speed_mps=20.0)
    nxt = _act(env, ACCELERATE)
    assert nxt[DISTANCE_KEY].item() == pytest.approx(102.0, abs=0.1)  # 20 m/s for 0.1 s


@pytest.mark.parametrize("pixels", [True, False])
def test_maybe_reset_gives_what_torchrl_generic_reset_merge_gives(pixels):
    # The env resets its finished cars itself (rendering only theirs); EnvBase.maybe_reset
    # merges a reset output into the step output with torch.where. Same data, same next steps.
    envs = [ProceduralRacingEnv("track2", batch_size=6, pixels=pixels) for _ in range(2)]
    tds = []
    for env in envs:
        env.set_seed(3)
        tds.append(env.reset())
    actions = torch.tensor([5, 4, 5, 0, 1, 4])  # cars 0 and 2 brake: stopped after the grace
    for step in range(80):
        results = []
        for env, td in zip(envs, tds, strict=True):
            td.set("action", actions)
            td = env.step(td)
            td_ = env._step_mdp(td)
            transition = td.clone()
            fast, generic = env.maybe_reset, super(ProceduralRacingEnv, env).maybe_reset
            results.append((fast if env is envs[0] else generic)(td_))
            # The merge writes into the new root only: the transition (its "next") is kept.
            assert (td == transition).all(), step
        fast, generic = results
        assert set(fast.keys(True, True)) == set(generic.keys(True, True))
        for key in generic.keys(True, True):
            assert torch.equal(fast[key], generic[key]), (step, key)
        tds = results
    assert envs[0]._steps.max() > envs[0]._steps.min()  # some cars were reset, some not


def _drive_until_some_cars_finish(env, td):
    """Steps (cars 0 and 2 brake to a stop) until a step finishes some cars; its step_mdp."""
    td.set("action", torch.tensor([5, 4, 5, 0]))
    for _ in range(200):
        td = env._step_mdp(env.step(td))
        if td["done"].any() and not td["done"].all():
            return td
    raise AssertionError("no car finished")


def test_a_step_that_finishes_cars_leaves_the_generator_to_the_reset():
    # The step observes the finished cars' new episodes ahead of maybe_reset, without
    # advancing the env's generator: a reset that follows without maybe_reset draws what it
    # would have drawn had the step not looked ahead.
    envs = [ProceduralRacingEnv("track2", batch_size=4, pixels=False) for _ in range(2)]
    for env in envs:
        env.set_seed(5)
    first = envs[0].reset()
    _drive_until_some_cars_finish(envs[0], first)
    envs[1].reset()
    after, second = envs[0].reset(), envs[1].reset()
    assert torch.equal(after[TRACK_POS_KEY], second[TRACK_POS_KEY])
    assert not torch.equal(first[TRACK_POS_KEY], second[TRACK_POS_KEY])


@pytest.mark.parametrize("between", ["set_seed", "partial_reset", "reset"])
def test_maybe_reset_draws_afresh_after_the_seed_or_cars_changed(between):
    # What the step prepared for maybe_reset is dropped once the seed changes or cars are
    # reset in between: the result is EnvBase's generic reset of the same state.
    envs = [ProceduralRacingEnv("track2", batch_size=4, pixels=True) for _ in range(2)]
    results = []
    for env in envs:
        env.set_seed(3)
        td = _drive_until_some_cars_finish(env, env.reset())
        if between == "set_seed":
            env.set_seed(11)
        elif between == "partial_reset":
            env.reset(td.clone().set("_reset", torch.tensor([[False], [True], [False], [False]])))
        else:
            env.reset()
        reset = env.maybe_reset if env is envs[0] else super(ProceduralRacingEnv, env).maybe_reset
        td = reset(td)
        td.set("action", torch.full((4,), 4))
        results.append((td, env._step_mdp(env.step(td.clone()))))
    for fast, generic in zip(*results, strict=True):
        for key in generic.keys(True, True):
            assert torch.equal(fast[key], generic[key]), key


def test_step_output_is_complete_and_step_mdp_matches_torchrls():
    # CompleteStepMixin skips EnvBase's completion pass and replaces its step_mdp: both must be
    # what TorchRL's own would give, through episode ends and partial resets.
    env = ProceduralRacingEnv(
        "track1", batch_size=4, pixels=False, rules=TerminationRules(max_episode_steps=7)
    )
    env.set_seed(0)
    reference = _StepMDP(env, exclude_action=False)
    generator = torch.Generator().manual_seed(0)
    td, dones = env.reset(), 0
    for _ in range(20):
        td.set("action", torch.randint(0, 6, (4,), generator=generator))
        td.set(("state", "probe"), torch.zeros(4, 2))  # a nested extra, carried over
        stepped = env.step(td)
        out = stepped["next"]
        completed = EnvBase._step_proc_data(env, out.copy())
        assert set(completed.keys(True, True)) == set(out.keys(True, True))
        for key in out.keys(True, True):
            assert completed.get(key) is out.get(key), key
        for key, spec in env.full_done_spec.items():
            assert out[key].shape == spec.shape and out[key].dtype == spec.dtype
        assert out["reward"].shape == env.reward_spec.shape
        assert out["reward"].dtype == env.reward_spec.dtype
        expected = reference(stepped)
        td = env._step_mdp(stepped)
        assert set(td.keys(True, True)) == set(expected.keys(True, True))
        for key in expected.keys(True, True):
            assert td.get(key) is expected.get(key), key
        for key in td.keys(True):
            assert is_tensor_collection(td.get(key)) == is_tensor_collection(expected.get(key))
        assert td["state"] is not stepped["state"] and td["state"] is not out["state"]
        dones += int(td["done"].sum())
        td = env.maybe_reset(td)
    assert dones > 0


@pytest.mark.parametrize("track", ["track2", "pretrain"])
def test_new_episodes_start_at_the_track_coordinates_of_the_cars_pose(track):
    # A reset observes its cars at the coordinates they were placed at, without projecting them
    # back onto the track: the projection of their pose gives the same to rounding.
    env = ProceduralRacingEnv(track, batch_size=32, pixels=False)
    env.set_seed(7)
    for partial in (False, True):
        td = env.reset()
        if partial:  # half the cars restart after driving a while
            for _ in range(5):
                td = env.step(td.set("action", torch.full((32,), 4)))["next"]
            td = env.reset(td.set("_reset", torch.rand(32, 1) < 0.5))
        car, trk = env._car, env.track
        index, s, d, heading = trk.project(car.x, car.y, env._index)
        angle = torch.remainder(car.heading - heading + math.pi, 2 * math.pi) - math.pi
        assert torch.allclose(td[TRACK_POS_KEY].squeeze(-1).double(), d / trk.half_width_m)
        assert torch.allclose(td[ANGLE_KEY].squeeze(-1).double(), angle, atol=1e-6)
        gap = torch.remainder(td[DISTANCE_KEY].squeeze(-1).double() - s, trk.length_m)
        assert torch.minimum(gap, trk.length_m - gap).max() < 1e-3
        samples = trk.centre.shape[0]
        off = torch.remainder(env._index - index, samples)
        assert torch.minimum(off, samples - off).max() <= 1  # nearest sample, or its neighbour
