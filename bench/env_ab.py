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

import tempfile
from pathlib import Path

from ab import ab_parser, import_package_at, interleaved_ms_per_step, parse_ab_args, report


def main() -> None:
    parser = ab_parser(__doc__, "env", rounds=24, block=100)
    parser.add_argument("--no-pixels", dest="pixels", action="store_false")
    args = parse_ab_args(parser)
    with tempfile.TemporaryDirectory() as folder:
        base = import_package_at(args.base, Path(folder), "torchrl_srl.envs.procedural")
        base_class = base.ProceduralRacingEnv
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
