"""The A/B bench scripts run against a git revision and print their figure (bench/ab/)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "figure"), [("env_ab", "env_ab_speedup"), ("camera_ab", "camera_ab_speedup")]
)
def test_ab_script_compares_against_a_revision_and_prints_its_figure(script, figure):
    out = subprocess.run(
        [
            sys.executable,
            f"bench/{script}.py",
            "--base",
            "HEAD",
            "--rounds",
            "2",
            "--block",
            "3",
            "--batch",
            "2",
        ],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert re.fullmatch(rf"{figure}=\d+\.\d{{3}}", out.splitlines()[-1])
