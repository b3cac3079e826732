"""A saved or committed run's best parameters on any tracks, on demand.

    python -m torchrl_srl.experiments.evaluate results/fig3-short/alt/track1/seed0

rebuilds the run's model and envs from its ``config.yaml``, loads the parameters its
evaluations ran (a run directory's latest checkpoint, or an exported run's
``best_parameters.pt``; ``--parameters final``: ``model.pt``) and drives the evaluation policy
(§IV: epsilon = ``eval.epsilon``, no learning) for ``eval.steps`` env steps (``--steps N``) on
each track: by default the training track, then the test tracks; ``--tracks`` names others.
It prints the mean reward per step on each (``--json``: one line per track). The figure is a
fresh sample of what the run's ``eval.jsonl`` records, not a replay of it: the evaluation envs
and the epsilon draws are seeded by ``--seed``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from omegaconf import OmegaConf

from torchrl_srl.diagnostics.saved import PARAMETERS, evaluate_run
from torchrl_srl.errors import input_errors


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", help="a run directory or an exported run (with config.yaml)")
    parser.add_argument("--tracks", nargs="+", help="tracks to drive (default: train, then test)")
    parser.add_argument(
        "--parameters",
        choices=PARAMETERS,
        default="best",
        help="best: the best-episode parameters its evaluations ran; final: model.pt",
    )
    parser.add_argument("--steps", type=int, default=None, help="env steps per track")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="one JSON line per track")
    args = parser.parse_args(argv)
    if args.steps is not None and args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    results = evaluate_run(
        args.run_dir, args.tracks, parameters=args.parameters, steps=args.steps, seed=args.seed
    )
    cfg = OmegaConf.load(Path(args.run_dir) / "config.yaml")
    steps = args.steps or cfg.eval.steps
    if args.json:
        for track, mean_reward in results.items():
            print(json.dumps({"track": track, "mean_reward": mean_reward, "steps": steps}))
        return
    names = {t: f"{t} (train)" if t == cfg.env.train_track else t for t in results}
    width = max(map(len, names.values()))
    for track, mean_reward in results.items():
        print(f"{names[track]:<{width}} {mean_reward:>9.3f} reward/step")
    print(
        f"evaluate: {cfg.method} trained on {cfg.env.train_track}, {args.parameters} parameters, "
        f"{steps} steps a track, seed {args.seed}"
    )


if __name__ == "__main__":
    with input_errors():  # a bad argument or input file: one short message
        main()
