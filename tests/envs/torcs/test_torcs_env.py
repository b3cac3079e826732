"""TorcsEnv against the real TORCS: driving, sensors, shared rules, resets, faults, many envs."""

import functools
import logging
import os
import signal
import socket
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import pytest
import torch
from torchrl.envs import EnvBase, ParallelEnv, SerialEnv
from torchrl.envs.utils import _StepMDP, check_env_specs

from tests.envs.tensordicts import same_entries
from tests.envs.torcs.test_torcs_protocol import obs_datagram
from torchrl_srl.envs.constants import (
    NUM_TRACK_SENSORS,
    TRACK_OFF_VALUE,
    TRACK_SENSOR_ANGLES_DEG,
)
from torchrl_srl.envs.rules import TerminationRules, reward
from torchrl_srl.envs.torcs import TorcsEnv, protocol
from torchrl_srl.envs.torcs.protocol import SCR_SLICES
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy

pytestmark = pytest.mark.torcs

TRACK = "g-track-1"  # 2.06 km: a lap is ~1070 steps, well under a second of wall time


@pytest.fixture
def make_env(torcs_envs):
    return torcs_envs


def scr(td, name):
    return td["scr"][..., SCR_SLICES[name]]


def constant_policy(action: int):
    def policy(td):
        td.set("action", torch.tensor(action))
        return td

    return policy


@pytest.mark.parametrize("named_scr", [False, True])
def test_specs_pass_check_env_specs(make_env, named_scr):
    env = make_env(named_scr=named_scr)
    check_env_specs(env, seed=0)
    td = env.reset()
    if named_scr:
        assert td["scr", "wheelSpinVel"].shape == (4,)
    else:
        assert td["scr"].shape == (protocol.SCR_FLOATS,)


@pytest.mark.parametrize("named_scr", [False, True])
def test_step_output_is_complete_and_step_mdp_matches_torchrls(make_env, named_scr):
    env = make_env(named_scr=named_scr)
    reference = _StepMDP(env, exclude_action=False)
    policy = LaneKeepingPolicy()

    def policy_with_extras(td):
        # Entries a policy may add, at the root and nested: step_mdp carries them over.
        td.set("extra", torch.ones(2))
        td.set(("aux", "value"), torch.zeros(1))
        td.set(("state", "probe"), torch.zeros(3))
        return policy(td)

    td = env.reset()
    for _ in range(30):
        stepped = env.step(policy_with_extras(td))
        out = stepped["next"]
        # EnvBase's completion pass (which TorcsEnv skips) would change nothing.
        completed = EnvBase._step_proc_data(env, out.copy())
        same_entries(completed, out)
        for key, spec in env.full_done_spec.items():
            assert out[key].shape == spec.shape and out[key].dtype == spec.dtype
        assert out["reward"].shape == env.reward_spec.shape
        expected = reference(stepped)
        td = env._step_mdp(stepped)
        same_entries(td, expected)
        assert td["state"] is not stepped["state"] and td["state"] is not out["state"]
    # With type checks on, EnvBase's own pass runs (and passes).
    env.run_type_checks = True
    env.step(policy(td))


@pytest.mark.parametrize("break_when_any_done", [False, True])
def test_rollout_is_torchrls_on_the_same_drive(make_env, break_when_any_done):
    # TORCS's physics is deterministic: the same actions from a fresh race give the same race.
    env = make_env()
    policy = LaneKeepingPolicy()
    expected = EnvBase.rollout(env, 300, policy, break_when_any_done=break_when_any_done)
    result = env.rollout(300, policy, break_when_any_done=break_when_any_done)
    assert result.shape == expected.shape == (300,)
    assert list(result.keys(True, True)) == list(expected.keys(True, True))
    assert (result == expected).all()
    assert result.names == expected.names == ["time"]


def test_lane_keeping_completes_a_lap(make_env):
    env = make_env(rules=TerminationRules(max_episode_steps=None))
    rollout = env.rollout(5000, LaneKeepingPolicy(), break_when_any_done=True)
    last = rollout[-1]["next"]
    assert last["terminated"].item() and not last["truncated"].item()
    # It ended on the lap rule: still driving forward on the track, one track length covered.
    assert last["state", "speed_mps"].item() > 10
    assert torch.cos(last["state", "angle"]).item() > 0.9
    assert abs(last["state", "track_pos"].item()) < 1
    start_distance = rollout[0]["state", "distance_m"].item()
    assert (
        scr(last, "distRaced").item() >= start_distance - 1
    )  # the car starts just before the line
    assert scr(last, "distRaced").item() == pytest.approx(2057, abs=15)
    assert env.faults == 0 and env.garbled_datagrams == 0


def test_range_finders_are_symmetric_when_centred_on_a_straight(make_env):
    env = make_env()
    policy = LaneKeepingPolicy()
    td = env.reset()
    for _ in range(400):
        state = td["state"]
        centred = abs(state["track_pos"].item()) < 0.02 and abs(state["angle"].item()) < 0.005
        if centred and state["curvature_ahead"].abs().max().item() == 0.0:
            break
        td = env.step(policy(td))["next"]
    else:
        pytest.fail("the lane keeper never centred the car on a straight")
    track = td["track"]
    # Beams that reach the side edges within the straight: -90..-30 against +90..+30 degrees.
    for i in range(NUM_TRACK_SENSORS // 2 - 2):
        assert TRACK_SENSOR_ANGLES_DEG[i] == -TRACK_SENSOR_ANGLES_DEG[-1 - i]
        assert track[i].item() == pytest.approx(track[-1 - i].item(), rel=0.05), i
    # trackPos ~ 0, and the two 90-degree beams span the road width (g-track-1: 10 m).
    assert abs(scr(td, "trackPos").item()) < 0.02
    assert track[0].item() + track[-1].item() == pytest.approx(15.0, abs=0.1)


def test_reward_and_termination_follow_the_shared_rules(make_env):
    rules = TerminationRules(grace_period_s=5.0, stop_speed_mps=0.5, max_episode_steps=None)
    env = make_env(rules=rules)
    # Hard left at low throttle: the car leaves the road and ends up pointing the wrong way.
    rollout = env.rollout(2000, constant_policy(1), break_when_any_done=True)
    nxt = rollout["next"]
    # Eq. (12) written out on TORCS's own SCR readings (speedX in km/h; angle and trackPos in
    # SCR's signs, which cos, |sin| and |d| ignore), not on the values the bridge derived from
    # them: a wrong unit or normalisation there, or in the shared rule, shows here.
    speed_mps = scr(nxt, "speedX") / 3.6
    angle, track_pos = scr(nxt, "angle"), scr(nxt, "trackPos")
    eq_12 = speed_mps * (torch.cos(angle) - torch.sin(angle).abs() - track_pos.abs())
    assert eq_12.abs().max() > 1.0  # the car moved: the check is not 0 == 0
    torch.testing.assert_close(nxt["reward"], eq_12, rtol=1e-4, atol=1e-4)
    # The one-car path (Python floats) and the batched tensor form are the same shared rule.
    batched = reward(nxt["state", "speed_mps"], nxt["state", "angle"], nxt["state", "track_pos"])
    torch.testing.assert_close(nxt["reward"], batched)
    wrong_way = torch.cos(nxt["state", "angle"]) < 0
    assert nxt["terminated"][-1].item() and not nxt["truncated"][-1].item()
    assert not nxt["done"][:-1].any()
    # Nothing else can have ended it early: it is the first step pointing the wrong way, or the
    # car stopped after the grace period.
    stopped = nxt["state", "speed_mps"][-1].item() < rules.stop_speed_mps
    assert wrong_way[-1].item() or stopped
    assert not wrong_way[:-1].any()
    # Off the track, every range finder reads the off value.
    off = nxt["state", "track_pos"].abs().squeeze(-1) > 1
    assert off.any()
    assert (nxt["track"][off] == TRACK_OFF_VALUE).all()


def test_a_stopped_car_terminates_after_the_grace_period(make_env):
    rules = TerminationRules(grace_period_s=2.0, max_episode_steps=None)
    env = make_env(rules=rules)
    rollout = env.rollout(500, constant_policy(5), break_when_any_done=True)  # brake only
    assert rollout["next", "terminated"][-1].item()
    # One step is 5 robot periods of 0.020-0.022 s: 2 s is 19-20 steps.
    assert 18 <= rollout.shape[0] <= 22


def test_episode_step_limit_truncates(make_env):
    env = make_env(rules=TerminationRules(max_episode_steps=25))
    rollout = env.rollout(100, LaneKeepingPolicy(), break_when_any_done=True)
    assert rollout.shape[0] == 25
    assert rollout["next", "truncated"][-1].item() and not rollout["next", "terminated"][-1].item()


def test_reset_starts_a_new_episode_in_the_same_torcs_then_a_fresh_one(make_env):
    env = make_env(races_per_process=2)
    first = env.reset()
    pid = env.torcs_pid
    env.rollout(300, LaneKeepingPolicy(), auto_reset=False, tensordict=first)
    second = env.reset()
    assert env.torcs_pid == pid  # the event's next race
    third = env.reset()
    assert env.torcs_pid != pid  # the event was used up: a fresh TORCS
    for td in (second, third):
        # Back on the grid: same position as the first episode, nothing raced, clock restarted.
        torch.testing.assert_close(td["state"], first["state"])
        assert scr(td, "distRaced").item() == 0
        assert scr(td, "curLapTime").item() < 0.1
    assert env.faults == 0


def test_sigkill_mid_episode_truncates_and_the_training_loop_goes_on(make_env, caplog):
    env = make_env()
    policy = LaneKeepingPolicy()
    calls, killed = [], []

    def killing_policy(td):
        calls.append(None)
        if len(calls) == 51:  # TORCS dies while the bridge waits for the 51st action
            killed.append(env.torcs_pid)
            os.kill(env.torcs_pid, signal.SIGKILL)
        return policy(td)

    with caplog.at_level(logging.WARNING):
        rollout = env.rollout(300, killing_policy, break_when_any_done=False)
    assert killed, "the policy never killed TORCS"
    assert rollout.shape[0] == 300  # the loop was not interrupted
    nxt = rollout["next"]
    broken = nxt["done"].squeeze(-1).nonzero().squeeze(-1).tolist()
    assert broken == [50]
    assert nxt["truncated"][50].item() and not nxt["terminated"][50].item()
    assert nxt["reward"][50].item() == 0
    # Recovery: a fresh TORCS, a new episode from the grid, driving again.
    assert env.torcs_pid not in (None, killed[0])
    assert nxt["state", "speed_mps"][-1].item() > 5
    assert env.faults == 1
    assert "exit status -9" in caplog.text


def test_sigstop_hang_times_out_truncates_and_recovers(make_env, caplog):
    env = make_env(receive_timeout_s=0.5)
    td = env.reset()
    policy = LaneKeepingPolicy()
    for _ in range(10):
        td = env.step(policy(td))["next"]
    hung = env.torcs_pid
    os.kill(hung, signal.SIGSTOP)
    start = time.monotonic()
    with caplog.at_level(logging.WARNING):
        out = env.step(policy(td))["next"]
    waited = time.monotonic() - start
    assert 0.5 <= waited < 3
    assert out["truncated"].item() and out["done"].item() and not out["terminated"].item()
    assert "no reply for step 11 within 0.5 s" in caplog.text
    # The hung TORCS was killed and reaped (our child, so its pid is gone, not a zombie).
    with pytest.raises(ProcessLookupError):
        os.kill(hung, 0)
    td = env.reset()
    rollout = env.rollout(50, policy, auto_reset=False, tensordict=td)
    assert rollout.shape[0] == 50 and env.torcs_pid != hung


def test_garbled_and_stale_datagrams_are_counted_and_dropped(make_env, caplog):
    env = make_env()
    td = env.reset()
    port = env._link.port
    intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    policy = LaneKeepingPolicy()
    stale = protocol.HEADER.pack(protocol.MAGIC_OBS, protocol.VERSION, protocol.KIND_BYE, 999, 0)
    with caplog.at_level(logging.WARNING):
        for i in range(20):
            intruder.sendto(b"\x00garbage" * (i + 1), ("127.0.0.1", port))
            intruder.sendto(stale, ("127.0.0.1", port))
            td = env.step(policy(td))["next"]
    intruder.close()
    assert env.garbled_datagrams >= 1 and env.stale_datagrams >= 1
    assert "rejected datagram #1" in caplog.text
    assert env.faults == 0 and not td["done"].item()


def test_a_forged_end_of_race_or_observation_from_another_process_is_ignored(make_env):
    # Another local process that knows the port, episode and step (all easy to guess) sends an
    # end-of-race and an observation at 123 m/s ahead of every real one.
    env = make_env()
    td = env.reset()
    link = env._link
    intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    forged_values = [123.0] * link.layout.n_floats
    policy = LaneKeepingPolicy()
    for _ in range(30):
        bye = protocol.HEADER.pack(
            protocol.MAGIC_OBS, protocol.VERSION, protocol.KIND_BYE, link.episode, link.step
        )
        obs = obs_datagram(link.episode, link.step + 1, values=forged_values, layout=link.layout)
        intruder.sendto(bye, ("127.0.0.1", link.port))
        intruder.sendto(obs, ("127.0.0.1", link.port))
        time.sleep(0.002)  # both are queued before the bridge's reply
        td = env.step(policy(td))["next"]
        assert not td["done"].item()
        assert (td["state"] != 123.0).all()
    intruder.close()
    assert env.stale_datagrams >= 60 and env.faults == 0


def test_the_bridge_never_applies_a_stale_or_foreign_action(make_env):
    # TORCS is deterministic, so replies for other steps or episodes (full throttle, hard left)
    # sent ahead of every real one must leave the trajectory bit-identical.
    def drive(env, inject):
        td = env.reset()
        policy, states = LaneKeepingPolicy(), []
        for _ in range(60):
            link = env._link
            if inject:
                others = [(link.episode, link.step + 1), (link.episode + 7, link.step)]
                if link.step > 0:
                    others.append((link.episode, link.step - 1))
                for episode, step in others:
                    link.send(protocol.encode_act(episode, step, 1.0, 1.0, 0.0))
            td = env.step(policy(td))["next"]
            states.append(td["state"].clone())
        return torch.stack(states)

    clean, injected = drive(make_env(), False), drive(make_env(), True)
    assert (clean == injected).all()


def test_two_envs_at_once_in_a_serial_env():
    envs = SerialEnv(2, functools.partial(TorcsEnv, TRACK))
    try:
        rollout = envs.rollout(200, LaneKeepingPolicy(), break_when_any_done=False)
        assert rollout.shape == (2, 200)
        # Both cars drove the same deterministic race independently.
        torch.testing.assert_close(rollout[0]["next", "state"], rollout[1]["next", "state"])
        assert (rollout["next", "state", "speed_mps"][:, -1] > 10).all()
    finally:
        envs.close()


@pytest.mark.slow
def test_two_workers_in_a_parallel_env():
    envs = ParallelEnv(2, functools.partial(TorcsEnv, TRACK, races_per_process=2))
    try:
        rollout = envs.rollout(1500, LaneKeepingPolicy(), break_when_any_done=False)
        assert rollout.shape == (2, 1500)
        assert rollout["next", "done"].sum(1).min() >= 1  # a lap each, then the next episode
        assert (rollout["next", "state", "speed_mps"][:, -1] > 5).all()
    finally:
        envs.close()


def test_bad_arguments_are_rejected_with_the_value():
    leftovers = set(Path(tempfile.gettempdir()).glob("torchrl-srl-torcs-*"))
    with pytest.raises(ValueError, match=r"unknown TORCS track 'no-such-track'.*g-track-1"):
        TorcsEnv("no-such-track")
    with pytest.raises(ValueError, match="frame_skip must be a positive int, got 0"):
        TorcsEnv(TRACK, frame_skip=0)
    with pytest.raises(ValueError, match="track_sensor_angles_deg must be 19 angles"):
        TorcsEnv(TRACK, track_sensor_angles_deg=[0.0])
    # No folder of its own left behind (a launch may remove those of dead owners).
    assert set(Path(tempfile.gettempdir()).glob("torchrl-srl-torcs-*")) <= leftovers


@pytest.mark.parametrize(
    ("action", "reason"),
    [
        (torch.tensor(6), "action index out of range"),
        (torch.tensor(-1), "action index out of range"),
        (torch.tensor(1.0), "integer indices"),
        (torch.tensor([0, 1]), "shape"),
    ],
)
def test_bad_action_is_rejected_by_the_shared_check(make_env, action, reason):
    env = make_env()
    td = env.reset()
    with pytest.raises(ValueError, match=reason):
        env.step(td.set("action", action))


def test_action_with_a_trailing_unit_dim_is_accepted(make_env):
    env = make_env()
    td = env.reset()
    assert not env.step(td.set("action", torch.tensor([4])))["next", "done"].item()


def test_torcs_cpus_sets_the_affinity_of_torcs_only(make_env):
    cpu = min(os.sched_getaffinity(0))
    before = os.sched_getaffinity(0)
    env = make_env(torcs_cpus=[cpu])
    env.reset()
    assert os.sched_getaffinity(env.torcs_pid) == {cpu}
    assert os.sched_getaffinity(0) == before
    with pytest.raises(ValueError, match="torcs_cpus must be a non-empty set"):
        TorcsEnv(TRACK, torcs_cpus=[10_000])


def test_close_removes_the_temporary_folder_and_stops_torcs(make_env):
    env = make_env()
    env.reset()
    pid, workdir = env.torcs_pid, env._link.torcs.workdir
    assert workdir.is_dir()
    env.close()
    assert not workdir.exists()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


@pytest.mark.slow
def test_multi_process_collector_runs_torcs_workers():
    from torchrl.collectors import MultiSyncCollector

    collector = MultiSyncCollector(
        [functools.partial(TorcsEnv, TRACK)] * 2,
        LaneKeepingPolicy(),
        frames_per_batch=400,
        total_frames=800,
        auto_register_policy_transforms=False,
    )
    try:
        batches = list(collector)
    finally:
        collector.shutdown()
    assert len(batches) == 2
    for batch in batches:
        assert batch.numel() == 400
        assert (batch["next", "state", "speed_mps"].max() > 10).item()


def test_a_reset_in_a_short_lived_thread_leaves_its_torcs_running(make_env):
    env = make_env()
    first = []
    thread = threading.Thread(target=lambda: first.append(env.reset()))
    thread.start()
    thread.join()  # the thread that launched TORCS is gone
    time.sleep(0.5)
    assert env._link.torcs.alive()
    td = env.step(LaneKeepingPolicy()(first[0]))["next"]
    assert env.faults == 0 and not td["done"].item()


def test_a_launch_removes_the_temporary_folders_of_dead_owners(make_env, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f"torchrl-srl-torcs-{dead.pid}-abc123"
    mine = tmp_path / f"torchrl-srl-torcs-{os.getpid()}-abc123"
    for folder in (stale, mine):
        (folder / "local").mkdir(parents=True)
    make_env()
    assert not stale.exists() and mine.exists()


def test_continuous_controls_drive_torcs_as_the_same_table_row(make_env):
    """TORCS is deterministic: a table row given as controls drives exactly as its index."""
    discrete, continuous = make_env(), make_env(actions="continuous")
    check_env_specs(continuous, seed=0)
    rollouts = []
    for env, action in ((discrete, torch.tensor(4)), (continuous, torch.tensor([0.0, 0.6]))):
        td = env.reset()
        speeds = []
        for _ in range(40):
            td = env.step(td.set("action", action))["next"].clone()
            speeds.append(td["state", "speed_mps"].item())
        rollouts.append(speeds)
    assert rollouts[0] == rollouts[1]
    assert rollouts[0][-1] > 5
    with pytest.raises(ValueError, match=r"out of \[-1.0, 1.0\]"):
        continuous.step(continuous.reset().set("action", torch.tensor([0.0, 2.0])))
