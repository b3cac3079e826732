import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from torchrl_srl.experiments.launcher_watch import LAUNCHER_ENV, LauncherWatch

ROOT = Path(__file__).resolve().parents[2]
# A worker as a launcher runs it: a job (SIGTERM asks the run to stop, as the training loop's
# StopRequest does), then waiting for the next one. "busy" is killed in its job, "idle" after.
WORKER = """
import signal, sys, time
from torchrl_srl.experiments.launcher_watch import LauncherWatch
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
with LauncherWatch(poll_s=0.05) as watch:
    print("job", watch.launcher, flush=True)
    while sys.argv[1] == "busy" and not stop:
        time.sleep(0.01)
    print("stopped with a checkpoint" if stop else "done", flush=True)
time.sleep(60)
print("took another job", flush=True)
"""
LAUNCHER = f"""
import subprocess, sys, time
from torchrl_srl.experiments.launcher_watch import mark_launcher
mark_launcher()
subprocess.Popen([sys.executable, "-c", {WORKER!r}, sys.argv[1]])
time.sleep(120)
"""


@pytest.mark.parametrize(
    ("worker", "after_the_kill"), [("busy", "stopped with a checkpoint\n"), ("idle", "")]
)
def test_a_killed_launchers_worker_stops_its_job_and_exits(worker, after_the_kill):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    launcher = subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, worker], env=env, stdout=subprocess.PIPE, text=True
    )
    assert launcher.stdout.readline() == f"job {launcher.pid}\n"
    if worker == "idle":
        assert launcher.stdout.readline() == "done\n"
    launcher.send_signal(signal.SIGKILL)
    # The pipe closes once the worker, the last process writing to it, has exited.
    assert launcher.communicate(timeout=30)[0] == after_the_kill


def test_a_job_whose_launcher_is_gone_does_not_start(monkeypatch):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    monkeypatch.setenv(LAUNCHER_ENV, f"{socket.gethostname()}:{dead.pid}")
    assert LauncherWatch().launcher_gone()


def test_a_job_in_the_launchers_own_process_or_on_another_host_is_not_watched(monkeypatch):
    for value in (f"{socket.gethostname()}:{os.getpid()}", "elsewhere:1", ""):
        monkeypatch.setenv(LAUNCHER_ENV, value)
        watch = LauncherWatch()
        assert watch.launcher is None and not watch.launcher_gone()
