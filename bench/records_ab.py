"""Whether this checkout's training records are bitwise those of a git revision on a fixed seed.

A grid runs from one fixed commit; a later commit may join it only if its records are bitwise
that commit's. This runs each recipe once on each side (``git archive`` of the revision's
package and recipes, then this checkout), one after the other in the same run directory (the
records name it), and compares ``episodes.jsonl`` and ``eval.jsonl`` byte for byte. The last
line is ``records_identical=true`` or ``records_identical=false``.

Run: ``PYTHONPATH=. python bench/records_ab.py --base b3d48a7`` (the stand-in, smoke budget,
seed 3, rl/sim/alt); ``--set tracks=torcs 'env.modalities=[track,car]' total_steps=3000`` for
real TORCS.
"""

from __future__ import annotations

import argparse
import io
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

RECORDS = ("episodes.jsonl", "eval.jsonl")
ROOT = Path(__file__).resolve().parents[1]


def extract(rev: str, folder: Path) -> Path:
    """The package and recipes of ``rev`` under ``folder``."""
    try:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", rev, "torchrl_srl", "recipes"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        ).stdout
    except subprocess.CalledProcessError as err:
        raise SystemExit(f"--base {rev!r}: {err.stderr.decode().strip()}") from None
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def records(tree: Path, recipe: str, run_dir: Path, overrides: list[str]) -> dict[str, bytes]:
    """The records of one run of ``recipe`` from the checkout at ``tree``."""
    shutil.rmtree(run_dir, ignore_errors=True)
    command = [sys.executable, str(tree / "recipes" / f"{recipe}.py"), f"run_dir={run_dir}"]
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [*command, "logger.progress_bar=false", *overrides], env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(f"{recipe} at {tree} failed:\n{done.stderr[-2000:]}")
    return {name: (run_dir / name).read_bytes() for name in RECORDS}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", required=True, help="the git revision the grid runs from")
    parser.add_argument("--recipes", nargs="+", default=["rl_torcs", "sim_torcs", "alt_torcs"])
    parser.add_argument("--budget", default="smoke")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--set", nargs="*", default=[], help="overrides for both sides")
    args = parser.parse_args()
    overrides = [f"budget={args.budget}", f"seed={args.seed}", *args.set]
    identical = True
    with tempfile.TemporaryDirectory(prefix="records-ab-") as scratch:
        base = extract(args.base, Path(scratch) / "base")
        run_dir = Path(scratch) / "run"
        for recipe in args.recipes:
            theirs = records(base, recipe, run_dir, overrides)
            ours = records(ROOT, recipe, run_dir, overrides)
            for name in RECORDS:
                same = theirs[name] == ours[name]
                identical &= same
                lines = len(ours[name].splitlines())
                verdict = "identical" if same else "DIFFER"
                print(f"{recipe} {' '.join(args.set)} {name}: {verdict} ({lines} lines)")
    print(f"records_identical={str(identical).lower()}")


if __name__ == "__main__":
    main()
