import re
import subprocess
import sys
from pathlib import Path

import tomllib

import torchrl_srl

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_one_in_pyproject():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert torchrl_srl.__version__ == pyproject["project"]["version"]


def test_package_runs_as_module():
    out = subprocess.run(
        [sys.executable, "-m", "torchrl_srl"], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith(f"torchrl-srl {torchrl_srl.__version__}")


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```(?:bash|sh)?\n(.*?)```", text, re.S)
    assert block, "README must open with a code block holding the two commands"
    return [line for line in block.group(1).splitlines() if line and not line.startswith("#")]


def test_readme_opens_with_two_commands_and_ci_runs_the_second_verbatim():
    commands = _readme_commands()
    assert len(commands) == 2, commands
    install_and_run, install_and_test = commands
    assert install_and_run.startswith("python3 -m venv") and "pip install" in install_and_run
    assert install_and_run.endswith("python recipes/alt_torcs.py")  # the main job
    for line in commands:
        # One tested torch: the package's open range would let pip pick any release.
        assert "torch==2.13.0" in line
    assert "[test" in install_and_test
    ci = (ROOT / ".ci" / "run").read_text()
    assert install_and_test in ci.splitlines()


def test_any_two_test_folders_collect_together():
    """Each test folder has a conftest.py; --doctest-modules imports them as modules, and
    without package __init__ files two of them clash as 'conftest' ("import file mismatch")."""
    folders = sorted(p.parent for p in (ROOT / "tests").rglob("conftest.py"))
    folders = [f for f in folders if f != ROOT / "tests"]
    assert len(folders) >= 2
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"]
        + [str(f.relative_to(ROOT)) for f in folders],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout[-2000:]
