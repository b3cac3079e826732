"""TorcsEnv(pixels=True): driver's-eye frames from GUI TORCS on its own Xvfb display.

A fresh GUI TORCS takes 1.5-2 s to reach its first race, so these checks are few and marked slow.
"""

import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from torchrl_srl.envs.constants import IMAGE_CHANNELS, IMAGE_SIZE, PIXELS_KEY
from torchrl_srl.envs.torcs import DisplayError, TorcsEnv, TorcsFaultError, process
from torchrl_srl.envs.torcs.paths import load_install

pytestmark = [pytest.mark.torcs, pytest.mark.slow]

TRACK = "g-track-1"
STRAIGHT, HARD_TURN = 4, 0  # ACTION_TABLE: (0.0, 0.6) and (-0.5, 0.2), the sharpest turn


@pytest.fixture
def make_env(torcs_envs):
    """TorcsEnv with the camera on."""
    return lambda **kwargs: torcs_envs(pixels=True, **kwargs)


def drive(env, actions):
    """Reset, then step through ``actions``; the observations (reset first), stacked."""
    td = env.reset()
    frames, angles = [td[PIXELS_KEY].clone()], [td["state", "angle"].clone()]
    for action in actions:
        td = env.step(td.set("action", torch.tensor(action)))["next"]
        assert not td["done"].item()
        frames.append(td[PIXELS_KEY].clone())
        angles.append(td["state", "angle"].clone())
    return torch.stack(frames), torch.cat(angles)


def gray(frame: torch.Tensor) -> torch.Tensor:
    """Road-coloured pixels: unsaturated grey, neither sky-bright nor shadow-black."""
    f = frame.int()
    saturation = f.max(0).values - f.min(0).values
    value = f.float().mean(0)
    return (saturation < 25) & (value > 40) & (value < 160)


def test_pixel_specs_pass_check_env_specs(make_env):
    env = make_env()
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td[PIXELS_KEY].shape == (IMAGE_CHANNELS, IMAGE_SIZE, IMAGE_SIZE)
    assert td[PIXELS_KEY].dtype == torch.uint8
    assert env.observation_spec[PIXELS_KEY].is_in(td[PIXELS_KEY])


def test_frames_are_not_constant_and_change_as_the_car_moves(make_env):
    env = make_env()
    frames, _ = drive(env, [STRAIGHT] * 40)
    for frame in frames:
        assert frame.float().std() > 20  # a picture, not a blank buffer
        assert len(torch.unique(frame.reshape(3, -1), dim=1).T) > 100
    # The car accelerates along the straight: the view changes from step to step.
    change = (frames[1:].float() - frames[:-1].float()).abs().mean(dim=(1, 2, 3))
    assert (change[10:] > 0.5).all(), change
    assert (frames[40].float() - frames[0].float()).abs().mean() > 5


def test_road_sits_in_the_lower_half(make_env):
    env = make_env()
    frame = env.reset()[PIXELS_KEY]  # on the grid, on a straight, looking along the road
    road = gray(frame)
    centre = slice(IMAGE_SIZE // 4, 3 * IMAGE_SIZE // 4)
    # Below the middle (above the bonnet), centre columns: road surface.
    assert road[IMAGE_SIZE // 2 : IMAGE_SIZE * 3 // 4, centre].float().mean() > 0.8
    # The upper three eighths (sky, start banner): no road.
    assert road[: IMAGE_SIZE * 3 // 8].float().mean() < 0.05


def test_pixels_and_sensors_come_from_the_same_step(make_env):
    """Two episodes, identical for 12 steps; then one turns sharply. With frames from the same
    step as the sensors, the first 13 observations (frames and angles) agree and the 14th already
    differs in both; a frame one step late would still agree at the 14th."""
    env = make_env()
    k = 12
    frames_a, angles_a = drive(env, [STRAIGHT] * (k + 3))
    frames_b, angles_b = drive(env, [STRAIGHT] * k + [HARD_TURN] * 3)
    differ = (frames_a.float() - frames_b.float()).abs().mean(dim=(1, 2, 3))
    assert torch.equal(angles_a[: k + 1], angles_b[: k + 1])
    assert differ[: k + 1].max() < 0.05, differ  # deterministic physics and rendering
    assert abs(angles_b[k + 1] - angles_a[k + 1]).item() > 1e-3  # the turn shows in the sensors
    assert differ[k + 1] > 1.0, differ  # ... and in the frame of the same step
    assert (differ[k + 2 :] > differ[k + 1]).all()


def test_sigkill_mid_episode_truncates_and_a_fresh_gui_torcs_drives_on(make_env, caplog):
    env = make_env()
    td = env.reset()
    for _ in range(5):
        td = env.step(td.set("action", torch.tensor(STRAIGHT)))["next"]
    killed = env.torcs_pid
    display = env._link.torcs.display
    os.kill(killed, signal.SIGKILL)
    with caplog.at_level(logging.WARNING):
        out = env.step(td.set("action", torch.tensor(STRAIGHT)))["next"]
    assert out["truncated"].item() and not out["terminated"].item()
    assert torch.equal(out[PIXELS_KEY], td[PIXELS_KEY])  # the last frame, not garbage
    assert "exit status -9" in caplog.text
    frames, _ = drive(env, [STRAIGHT] * 20)
    assert env.torcs_pid not in (None, killed)
    assert env._link.torcs.display is display  # the same Xvfb serves the new TORCS
    assert (frames[20].float() - frames[0].float()).abs().mean() > 2


def test_sigstop_hang_times_out_truncates_and_recovers(make_env, caplog):
    env = make_env(receive_timeout_s=1.0)
    td = env.reset()
    for _ in range(5):
        td = env.step(td.set("action", torch.tensor(STRAIGHT)))["next"]
    hung = env.torcs_pid
    os.kill(hung, signal.SIGSTOP)
    start = time.monotonic()
    with caplog.at_level(logging.WARNING):
        out = env.step(td.set("action", torch.tensor(STRAIGHT)))["next"]
    assert 1.0 <= time.monotonic() - start < 4
    assert out["truncated"].item() and not out["terminated"].item()
    assert "no reply for step 6 within 1.0 s" in caplog.text
    with pytest.raises(ProcessLookupError):  # killed and reaped
        os.kill(hung, 0)
    frames, _ = drive(env, [STRAIGHT] * 10)
    assert env.torcs_pid != hung and frames.float().std() > 20


def test_close_leaves_no_xvfb_or_torcs_behind(make_env):
    env = make_env()
    env.reset()
    torcs_pid, xvfb_pid = env.torcs_pid, env._link.torcs.display.proc.pid
    workdir = env._link.torcs.workdir
    env.close()
    for pid in (torcs_pid, xvfb_pid):
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert not workdir.exists()


def test_a_killed_python_leaves_no_xvfb_or_torcs_behind():
    """The env's owner dies without closing it (SIGKILL): its Xvfb and TORCS die with it."""
    script = (
        "import os, sys, time\n"
        "from torchrl_srl.envs.torcs import TorcsEnv\n"
        f"env = TorcsEnv({TRACK!r}, pixels=True)\n"
        "env.reset()\n"
        "torcs = env._link.torcs\n"
        "print(torcs.pid, torcs.display.proc.pid, torcs.workdir, flush=True)\n"
        "time.sleep(60)\n"
    )
    owner = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, cwd=os.getcwd()
    )
    workdir = None
    try:
        fields = owner.stdout.readline().split()
        assert len(fields) == 3, "the owner did not start TORCS"
        pids, workdir = [int(p) for p in fields[:2]], fields[2]
        for pid in pids:
            os.kill(pid, 0)  # both running
    finally:
        owner.kill()
        owner.wait()
        if workdir is not None:  # the owner had no chance to remove it
            shutil.rmtree(workdir, ignore_errors=True)
    deadline = time.monotonic() + 10
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [pid for pid in pids if _running(pid)]
    assert not alive, f"left behind: {alive}"


def _running(pid: int) -> bool:
    """Alive and not a zombie (the killed owner's orphans are reaped by init, eventually)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_render_threads_are_llvmpipes_threads_in_torcs(make_env):
    for threads in (0, 1):
        env = make_env(render_threads=threads)
        env.reset()
        tasks = Path(f"/proc/{env.torcs_pid}/task")
        names = [(task / "comm").read_text().strip() for task in tasks.iterdir()]
        assert sum(name.startswith("llvmpipe") for name in names) == threads, names
        env.close()


def test_gui_config_sets_window_size_view_distance_and_no_hud(tmp_path):
    local = tmp_path / "local"
    shutil.copytree(load_install().config_dir, local, symlinks=True)
    process.configure_gui(local, IMAGE_SIZE)
    config = local / "config"
    screen = (config / "screen.xml").read_text()
    assert f'<attnum name="x" val="{IMAGE_SIZE}"/>' in screen
    assert f'<attnum name="y" val="{IMAGE_SIZE}"/>' in screen
    graph = (config / "graph.xml").read_text()
    assert f'<attnum name="fov factor" val="{process.VIEW_DISTANCE_FACTOR}"/>' in graph
    assert graph.count('<section name="Display Mode">') == 1
    assert graph.count('<attnum name="driver board" val="0"/>') == 2  # screen 0 and our car
    assert '<attstr name="state" val="disabled"/>' in (config / "sound.xml").read_text()
    (config / "graph.xml").write_text(graph.replace("fov factor", "fov"))
    with pytest.raises(RuntimeError, match="has no Graphic/fov factor"):
        process.configure_gui(local, IMAGE_SIZE)


def test_a_failed_setup_leaves_no_temporary_folder(monkeypatch):
    def broken(*args):
        raise OSError("disk full")

    monkeypatch.setattr(process, "configure_gui", broken)
    before = set(Path(tempfile.gettempdir()).glob("torchrl-srl-torcs-*"))
    with pytest.raises(OSError, match="disk full"):
        TorcsEnv(TRACK, pixels=True)
    assert set(Path(tempfile.gettempdir()).glob("torchrl-srl-torcs-*")) <= before


def test_missing_xvfb_or_xdotool_is_one_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(DisplayError, match=r"needs Xvfb \(Debian package xvfb\)"):
        TorcsEnv(TRACK, pixels=True)
    (tmp_path / "Xvfb").symlink_to("/usr/bin/Xvfb")
    with pytest.raises(DisplayError, match=r"needs xdotool \(Debian package xdotool\)"):
        TorcsEnv(TRACK, pixels=True)


def test_no_opengl_is_one_clear_error(make_env, monkeypatch):
    monkeypatch.setenv("LIBGL_DRIVERS_PATH", str(os.devnull))  # Mesa finds no GL driver
    env = make_env(receive_timeout_s=10.0)
    with pytest.raises(TorcsFaultError, match=r"(?s)needs OpenGL.*GLX"):
        env.reset()


def test_reset_runs_the_next_race_in_the_same_gui_torcs_then_a_fresh_one(make_env):
    """The event's next race replays the first episode exactly (frames included), without
    relaunching TORCS; when the event is used up a fresh TORCS does the same."""
    env = make_env(races_per_process=2)
    first, _ = drive(env, [STRAIGHT] * 30)
    pid = env.torcs_pid
    second, _ = drive(env, [STRAIGHT] * 30)
    assert env.torcs_pid == pid  # the event's next race
    third, _ = drive(env, [STRAIGHT] * 30)
    assert env.torcs_pid != pid  # the event was used up: a fresh TORCS
    assert torch.equal(second, first) and torch.equal(third, first)
    assert env.faults == 0 and env._link.torcs.launches == 2


def test_bad_camera_options_are_one_clear_error():
    with pytest.raises(ValueError, match="pixels must be a bool, got 1"):
        TorcsEnv(TRACK, pixels=1)
    for bad in (0, -1.0, True, "far"):
        with pytest.raises(ValueError, match=f"view_distance_factor must be > 0, got {bad!r}"):
            TorcsEnv(TRACK, pixels=True, view_distance_factor=bad)
    for bad in (-1, 1.0, False):
        with pytest.raises(ValueError, match=f"render_threads must be an int >= 0, got {bad!r}"):
            TorcsEnv(TRACK, pixels=True, render_threads=bad)


def test_the_virtual_display_admits_only_clients_with_its_cookie(make_env):
    env = make_env()
    env.reset()
    torcs = env._link.torcs

    def xdpyinfo(**env_vars):
        return subprocess.run(
            ["xdpyinfo"], env={**os.environ, **env_vars}, capture_output=True, timeout=30
        ).returncode

    assert xdpyinfo(DISPLAY=torcs.display.name, XAUTHORITY=os.devnull) != 0
    assert xdpyinfo(**torcs.display_env()) == 0
