"""Cost of DrQ's random shift (``buffer.random_shift``) against the update it feeds.

All three sensors, batch 16, one torch thread, in one process. Rounds alternate, back to back:
``--per-round`` rl updates (replay sample, double-DQN loss, backward, Adam) from a replay buffer
without a transform, and as many from the same buffer with ``RandomShift(4)``. Prints the median
over rounds of each per-update time, per clock, and the last line

    shift/plain=R.RRR

the time of an rl update with the shift over one without (the cheapest update, so the largest
share; sim and alt updates cost more).

    PYTHONPATH=. python bench/augment_cost.py [--rounds 21] [--per-round 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.augmentation import RandomShift
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods.updater import Updater
from torchrl_srl.modules import make_srl_model

BATCH = 16
MODALITIES = ("pixels", "track", "car")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=21)
    parser.add_argument("--per-round", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    transitions = random_transitions(1000, MODALITIES).exclude("index")
    buffers = {}
    for name, transform in (("plain", None), ("shift", RandomShift(4))):
        buffers[name] = TensorDictReplayBuffer(storage=LazyTensorStorage(1000), transform=transform)
        buffers[name].extend(transitions)
    updater = Updater(make_srl_model(MODALITIES), "rl")
    times = {(name, clock): [] for name in buffers for clock in ("wall", "cpu")}
    for _ in range(args.rounds + 1):  # the first round warms up and is dropped
        for name, replay in buffers.items():
            wall, cpu = time.perf_counter(), time.process_time()
            updater.run(replay, num_updates=args.per_round, batch_size=BATCH)
            times[(name, "wall")].append((time.perf_counter() - wall) / args.per_round)
            times[(name, "cpu")].append((time.process_time() - cpu) / args.per_round)
    for clock in ("wall", "cpu"):
        plain = statistics.median(times[("plain", clock)][1:])
        shift = statistics.median(times[("shift", clock)][1:])
        print(f"{clock}: plain {plain * 1e3:.2f} ms/update, shift {shift * 1e3:.2f} ms/update")
    plain = statistics.median(times[("plain", "cpu")][1:])
    shift = statistics.median(times[("shift", "cpu")][1:])
    print(f"shift/plain={shift / plain:.3f}")


if __name__ == "__main__":
    main()
