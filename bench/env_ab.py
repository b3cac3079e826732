"""A/B of the whole stand-in: this checkout's ``ProceduralRacingEnv`` against a git revision's, in
one process.

The package as of ``--base`` (``git archive`` into a temporary directory) is imported first and
its modules moved aside in ``sys.modules``, then this checkout's: each env keeps the code it was
built with. Both run the same random actions through ``step_and_maybe_reset``, in blocks of
``--block`` steps that alternate between them (order swapped every round), so that both meet the
same phases of a shared VM whose speed drifts within seconds. Prints each side's median ms per
step (CPU time) and the last line ``env_ab_speedup=S``: the median over rounds of base time /
this checkout's time (S > 1: this checkout is faster). Unlike ``camera_ab.py`` every part of
the env is swapped, so the figure includes the dynamics, sensors, resets and TorchRL layer.

Run: ``PYTHONPATH=. python bench/env_ab.py --base HEAD~1`` (``--help`` for options).
"""

from __future__ import annotations

import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from ab_runs import ab_parser, interleaved_ms_per_step, parse_ab_args, report

PACKAGE = "torchrl_srl"


def import_base(rev: str, folder: Path):
    """``ProceduralRacingEnv`` of the package as of git revision ``rev`` (extracted into
    ``folder``); the base's modules stay in ``sys.modules`` under ``base_`` names."""
    try:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", rev, PACKAGE], capture_output=True, check=True
        ).stdout
    except subprocess.CalledProcessError as err:
        message = err.stderr.decode().strip()
        raise SystemExit(f"--base {rev!r}: git archive failed: {message}") from err
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    if any(name == PACKAGE or name.startswith(PACKAGE + ".") for name in sys.modules):
        raise SystemExit(f"{PACKAGE} was imported before the base: run this script directly")
    sys.path.insert(0, str(folder))
    try:
        env_class = importlib.import_module(f"{PACKAGE}.envs.procedural").ProceduralRacingEnv
    finally:
        sys.path.pop(0)
    for name in [n for n in sys.modules if n == PACKAGE or n.startswith(PACKAGE + ".")]:
        sys.modules["base_" + name] = sys.modules.pop(name)
    return env_class


def main() -> None:
    parser = ab_parser(__doc__, "env", rounds=24, block=100)
    parser.add_argument("--no-pixels", dest="pixels", action="store_false")
    args = parse_ab_args(parser)
    with tempfile.TemporaryDirectory() as folder:
        base_class = import_base(args.base, Path(folder))
        from torchrl_srl.envs.procedural import ProceduralRacingEnv

        envs = {
            side: cls(args.track, batch_size=args.batch, pixels=args.pixels)
            for side, cls in (("base", base_class), ("this", ProceduralRacingEnv))
        }
        times = interleaved_ms_per_step(envs, args)
    labels = {"base": f"env of {args.base}", "this": "this checkout's env"}
    report(args, times, labels, "env_ab_speedup", pixels=args.pixels)


if __name__ == "__main__":
    main()
