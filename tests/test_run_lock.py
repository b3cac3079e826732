import json
import logging
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from tests.training.conftest import load_config
from torchrl_srl.run_lock import LOCK_FILE, RunLock, RunLocked, holder_of

ROOT = Path(__file__).resolve().parents[1]
HOLD = """
import sys, time
from tests.training.conftest import load_config
from torchrl_srl.run_lock import RunLock
with RunLock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(120)
"""


@pytest.fixture
def held(tmp_path):
    """A run directory whose lock another live process holds; yields (dir, that process)."""
    run_dir = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(run_dir)], env=env, stdout=subprocess.PIPE, text=True
    )
    assert holder.stdout.readline() == "held\n"
    yield run_dir, holder
    holder.kill()
    holder.wait()


def test_a_second_trainer_is_refused_naming_the_pid_and_host_that_hold_the_run(held):
    run_dir, holder = held
    expected = f"pid {holder.pid} on {socket.gethostname()}"
    with (
        pytest.raises(RunLocked, match=f"{run_dir} is being trained by {expected}"),
        RunLock(run_dir),
    ):
        pass
    assert holder_of(run_dir)["pid"] == holder.pid


def test_the_lock_of_a_killed_trainer_is_taken_over(held, caplog):
    run_dir, holder = held
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    assert holder_of(run_dir) is None
    with caplog.at_level(logging.WARNING), RunLock(run_dir):
        recorded = json.loads((run_dir / LOCK_FILE).read_text())
        assert (recorded["pid"], recorded["host"]) == (os.getpid(), socket.gethostname())
    assert f"taking over the lock of pid {holder.pid}" in caplog.text
    assert (run_dir / LOCK_FILE).read_text() == ""  # released


def test_one_process_holds_a_run_once_however_nested(tmp_path):
    with RunLock(tmp_path), RunLock(tmp_path):
        assert holder_of(tmp_path) is None  # not held by anyone else
    with RunLock(tmp_path):
        pass


def test_a_run_that_fails_before_writing_anything_leaves_no_directory(tmp_path):
    with pytest.raises(ValueError), RunLock(tmp_path / "new"):
        raise ValueError
    assert not (tmp_path / "new").exists()


def test_training_a_locked_run_is_refused_before_it_writes_anything(held):
    from torchrl_srl.training.loop import train

    run_dir, holder = held
    cfg = load_config("rl_torcs", "budget=smoke", "logger.progress_bar=false")
    with pytest.raises(RunLocked, match=f"pid {holder.pid}"):
        train(cfg, run_dir)
    assert sorted(p.name for p in run_dir.iterdir()) == [LOCK_FILE]
