"""``python -m torchrl_srl.diagnostics <run dir>``: the representation diagnostics of a saved run.

Prints one row per figure and one column per track (the training track first), or with
``--json`` one line per test track in the shape of an ``eval.jsonl`` record's ``diagnostics``.

The one module of the package above the harness: a command-line face over
:func:`torchrl_srl.experiments.evaluate.diagnose_run`, which rebuilds the saved run. The
package's other modules are metrics only and import neither ``training`` nor ``experiments``.
"""

from __future__ import annotations

import argparse
import json

from torchrl_srl.errors import input_errors
from torchrl_srl.experiments.evaluate import PARAMETERS, diagnose_run


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="The representation diagnostics of a saved run.")
    parser.add_argument("run_dir", help="a training run's directory (with config.yaml)")
    parser.add_argument(
        "--parameters",
        choices=PARAMETERS,
        default="best",
        help="best: the checkpoint's best-episode parameters (what evaluations ran); "
        "final: model.pt",
    )
    parser.add_argument("--steps", type=int, default=None, help="env steps per track")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="eval.jsonl-shaped lines")
    args = parser.parse_args(argv)
    train_track, diagnostics = diagnose_run(
        args.run_dir, parameters=args.parameters, steps=args.steps, seed=args.seed
    )
    if args.json:
        for track in diagnostics.tracks:
            print(json.dumps({"track": track, "diagnostics": diagnostics.record(track)}))
        return
    columns = {f"{train_track} (train)": diagnostics.train, **diagnostics.tracks}
    width = max(map(len, diagnostics.train))
    print(f"{'':<{width}}" + "".join(f" {name:>16}" for name in columns))
    for name in diagnostics.train:
        print(f"{name:<{width}}" + "".join(f" {c[name]:>16.3f}" for c in columns.values()))


if __name__ == "__main__":
    with input_errors():  # a bad argument or input file: one short message
        main()
