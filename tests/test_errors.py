"""Bad inputs to the commands end in a short message, with nothing built or left behind."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from torchrl_srl.errors import TRACEBACK_ENV

ROOT = Path(__file__).resolve().parents[1]


def _recipe(tmp_path, *args, **env):
    command = [sys.executable, str(ROOT / "recipes" / "rl_torcs.py"), "budget=smoke", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT), **env}
    return subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)


@pytest.mark.parametrize(
    ("argument", "message"),
    [
        ("env.train_track=track9", "env.train_track: unknown track 'track9': expected one of"),
        ("+optim.weight_decay=0.1", "declares no 'optim.weight_decay', so nothing would read it"),
        pytest.param(
            "rl.gamma=1.5", "rl.gamma=1.5: expected a number in [0, 1)", marks=pytest.mark.slow
        ),
        pytest.param(
            "srl.terms=[slowness,foo]",
            "unknown SRL term in srl.terms 'foo'",
            marks=pytest.mark.slow,
        ),
        pytest.param(
            "init.model=notes.txt",
            "init.model='notes.txt' is not a file torch.save wrote",
            marks=pytest.mark.slow,
        ),
        pytest.param(
            "resume=/nonexistent", "resume='/nonexistent': no config.yaml", marks=pytest.mark.slow
        ),
    ],
)
def test_a_bad_recipe_argument_is_a_short_message_leaving_no_run_directory(
    tmp_path, argument, message
):
    (tmp_path / "notes.txt").write_text("not a model")
    result = _recipe(tmp_path, f"run_dir={tmp_path / 'run'}", argument)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) <= 3 and message in lines[0], result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_the_switch_brings_the_traceback_back(tmp_path):
    result = _recipe(tmp_path, "rl.gamma=1.5", **{TRACEBACK_ENV: "1"})
    assert result.returncode != 0
    assert (
        "Traceback" in result.stderr
        and "rl.gamma=1.5: expected a number in [0, 1)" in result.stderr
    )


def test_an_added_config_group_is_declared_by_its_file_an_added_key_is_not():
    from hydra import initialize_config_dir

    from torchrl_srl.errors import refuse_undeclared_keys

    config_dir = str(Path(__file__).resolve().parents[1] / "recipes" / "config")
    with initialize_config_dir(config_dir=config_dir, version_base="1.3"):
        refuse_undeclared_keys("alt_torcs", ["+coefs=torcs_track_car", "seed=1"])  # a table
        with pytest.raises(ValueError, match=r"declares no 'optim\.weight_decay'"):
            refuse_undeclared_keys("alt_torcs", ["+optim.weight_decay=0.1"])


@pytest.mark.parametrize(
    ("script", "key"), [("rl_torcs.py", "run_dir"), ("reproduce.py", "results_root")]
)
def test_a_directory_argument_naming_a_file_is_a_short_message(tmp_path, script, key):
    (tmp_path / "notes.txt").write_text("a file")
    command = [sys.executable, str(ROOT / "recipes" / script), f"{key}={tmp_path / 'notes.txt'}"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) <= 3 and "is a file: expected a directory" in lines[0], result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize(
    ("script", "argument"),
    [
        ("rl_torcs.py", "env.backend=torcs"),
        ("reproduce.py", "track_set=torcs"),
        ("reproduce.py", "env.backend=torcs"),
    ],
)
def test_the_simulator_has_one_spelling_the_others_name_it(tmp_path, script, argument):
    command = [sys.executable, str(ROOT / "recipes" / script), argument]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) <= 3 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith(f"error: {argument}:") and "e.g. tracks=torcs" in lines[0]
    assert list(tmp_path.iterdir()) == []
