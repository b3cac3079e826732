"""What ``srl.coefs=dynamic`` costs per update, against the same updates with fixed c_i.

Two updaters of one method on the same replay buffer take turns, block by block (order swapped
every round), so that both meet the same phases of a shared VM whose speed drifts: one with
fixed c_i, one that re-measures them every ``--refresh`` updates. Prints per method the median
over rounds of the dynamic side's CPU time per update over the fixed side's, with the range:
``<method>_dynamic_cost=1.0xx`` (aim: under 1.05).

Run: ``PYTHONPATH=. python bench/dynamic_cost.py`` (``--pixels`` for the camera model,
``--help`` for options).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import PAPER_TERMS


def make(method: str, modalities: tuple[str, ...], refresh: int | None) -> Updater:
    torch.manual_seed(0)
    model = make_srl_model(modalities)
    terms = [
        t
        for t in PAPER_TERMS
        if not t.startswith("autoencoding_") or t.removeprefix("autoencoding_") in modalities
    ]
    updater = Updater(model, method, terms=terms, alt_phase_updates=256)
    if refresh is not None:
        updater.scale_dynamically(refresh_every=refresh, horizon=20 * refresh)
    return updater


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--methods", nargs="+", default=["sim", "alt"])
    parser.add_argument("--pixels", action="store_true", help="the camera model as well")
    parser.add_argument("--refresh", type=int, default=100, help="srl.dynamic.refresh_updates")
    parser.add_argument("--block", type=int, default=400, help="updates per timed block")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    modalities = ("pixels", "track", "car") if args.pixels else ("track", "car")
    replay = TensorDictReplayBuffer(storage=LazyTensorStorage(1000))
    replay.extend(random_transitions(1000, modalities).exclude("index"))
    medians = {}
    for method in args.methods:
        sides = {
            "fixed": make(method, modalities, None),
            "dynamic": make(method, modalities, args.refresh),
        }
        for updater in sides.values():  # warm-up, untimed
            updater.run(replay, args.refresh, 16)
        ratios = []
        for round_ in range(args.rounds):
            seconds = {}
            for name in sorted(sides, reverse=bool(round_ % 2)):
                start = time.process_time()
                sides[name].run(replay, args.block, 16)
                seconds[name] = time.process_time() - start
            ratios.append(seconds["dynamic"] / seconds["fixed"])
        medians[method] = statistics.median(ratios)
        print(
            f"{method}: dynamic / fixed CPU time per update {statistics.median(ratios):.3f} "
            f"[{min(ratios):.3f}-{max(ratios):.3f}] ({'+'.join(modalities)}, refresh every "
            f"{args.refresh}, {args.rounds} rounds of {args.block} updates)"
        )
    print(" ".join(f"{method}_dynamic_cost={cost:.3f}" for method, cost in medians.items()))


if __name__ == "__main__":
    main()
