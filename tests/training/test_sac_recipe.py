"""recipes/sac_torcs.py: SAC plus the SRL terms through the shared protocol."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from torchrl_srl.experiments.evaluate import evaluate_run
from torchrl_srl.training.loop import train

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # ~30-50 s: all three modalities, pixels rendered and encoded
def test_the_sac_recipe_runs_on_the_smoke_budget(tmp_path):
    """``python recipes/sac_torcs.py budget=smoke``, as a user runs it."""
    command = [sys.executable, "recipes/sac_torcs.py", "budget=smoke"]
    command += ["logger.progress_bar=false", f"run_dir={tmp_path}", "threads=1"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "done: 600 env steps" in done.stdout
    assert (tmp_path / "checkpoints" / "latest").exists() and (tmp_path / "model.pt").exists()
    evals = [json.loads(line) for line in (tmp_path / "eval.jsonl").read_text().splitlines()]
    assert {e["track"] for e in evals} == {"track2", "track3", "track4"}
    assert all(e["method"] == "sac" for e in evals)


def test_plain_sac_runs_the_protocol_and_its_checkpoint_resumes(smoke_config, tmp_path):
    cfg = smoke_config("sac_torcs", "env.modalities=[track,car]", "srl.terms=[]")
    result = train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps and result["num_updates"] > 0
    assert (tmp_path / "eval.jsonl").exists() and (tmp_path / "model.pt").exists()
    # Resuming the finished run loads every saved component (SAC's critics and alpha included).
    resumed = train(
        smoke_config(
            "sac_torcs", "env.modalities=[track,car]", "srl.terms=[]", f"resume={tmp_path}"
        ),
        tmp_path,
    )
    assert resumed["env_steps"] == result["env_steps"]
    assert resumed["num_updates"] == result["num_updates"]
    # Its saved parameters drive a track again through the actor's mean action.
    rewards = evaluate_run(tmp_path, ["track3"], steps=20)
    assert list(rewards) == ["track3"] and math.isfinite(rewards["track3"])


@pytest.mark.parametrize(
    ("recipe", "override", "named"),
    [
        ("sac_torcs", "env.actions=discrete", "method 'sac' acts in continuous actions"),
        ("sim_torcs", "env.actions=continuous", "method 'sim' acts in discrete actions"),
        ("sac_torcs", "env.actions=box", "method 'sac' acts in continuous actions, got"),
    ],
)
def test_actions_that_do_not_fit_the_method_are_named(recipe, override, named, smoke_config):
    with pytest.raises(ValueError, match=named):
        train(smoke_config(recipe, override), run_dir="/nonexistent")
