import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import torch
from omegaconf import OmegaConf
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

ROOT = Path(__file__).resolve().parents[2]
OVERRIDES = [
    "budget=smoke",
    "logger.progress_bar=false",
    "env.modalities=[track,car]",
    "total_steps=1500",
    "checkpoint.interval_steps=300",
]


def _run(*args: str, **kwargs) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, str(ROOT / "recipes" / "rl_torcs.py"), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        **kwargs,
    )


def _final_state(run_dir: Path):
    latest = (run_dir / "checkpoints" / "latest").read_text().strip()
    return torch.load(run_dir / "checkpoints" / latest / "state.pt", weights_only=False)


def _replay_actions(run_dir: Path) -> torch.Tensor:
    capacity = OmegaConf.load(run_dir / "config.yaml").buffer.capacity
    latest = (run_dir / "checkpoints" / "latest").read_text().strip()
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity))
    buffer.loads(run_dir / "checkpoints" / latest / "replay_buffer")
    return buffer.storage[: len(buffer)]["action"]


def test_a_run_killed_with_sigkill_resumes_to_the_same_counters_and_keeps_its_replay(tmp_path):
    reference_dir, killed_dir = tmp_path / "reference", tmp_path / "killed"
    reference = _run(*OVERRIDES, f"run_dir={reference_dir}")

    victim = _run(*OVERRIDES, f"run_dir={killed_dir}")
    deadline = time.monotonic() + 120
    while not (killed_dir / "checkpoints" / "latest").exists():
        assert victim.poll() is None, victim.stdout.read()
        assert time.monotonic() < deadline, "no checkpoint within 120 s"
        time.sleep(0.05)
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    saved_actions = _replay_actions(killed_dir)
    killed_at = _final_state(killed_dir)["counters"]["env_steps"]
    assert 0 < killed_at < 1500

    resumed = _run(f"resume={killed_dir}")
    assert resumed.wait(timeout=300) == 0, resumed.stdout.read()
    assert reference.wait(timeout=300) == 0, reference.stdout.read()

    final, expected = _final_state(killed_dir), _final_state(reference_dir)
    assert final["counters"]["env_steps"] == expected["counters"]["env_steps"] == 1500
    assert final["updater"]["num_updates"] == expected["updater"]["num_updates"]
    # The transitions collected before the kill are still the first ones in the replay.
    assert torch.equal(_replay_actions(killed_dir)[: len(saved_actions)], saved_actions)
