"""Cost of the representation diagnostics per evaluation, against the evaluation and the updates.

The alt recipe's config (paper settings, pixels+track+car, eval.steps = 2000, 2000 training-track
samples for the probes) on the stand-in, one torch thread, all in one process. The replay buffer
is first filled with ``--fill`` steps of uniform random driving on the training track (what a run
collects first). Then each round times, back to back:

- evaluation: ``eval.steps`` env steps of the evaluation policy on each of the three test tracks
  (what an evaluation costs without diagnostics);
- diagnostics: what :class:`~torchrl_srl.training.evaluation.Evaluator` adds to it, on that
  round's rollouts: the replay-buffer sample, its encoding, the probes, KNN-MSE and GTC;
- updates: ``--updates`` alt updates (one SRL phase and its RL phase) at batch 16.

Prints, per clock (wall time, and the process's CPU time, which other load on a shared machine
disturbs less), the medians over rounds and the diagnostics' share of one evaluation interval's
work: diagnostics / (evaluation + diagnostics + the interval's K/k x 10^4 updates); the interval's
collection is left out, so the true share of a run is smaller still.

    PYTHONPATH=. python bench/diagnostics_cost.py [--rounds 3] [--fill 5000] [--updates 256]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.envs.utils import RandomPolicy

from torchrl_srl.diagnostics import diagnose_rollouts, replay_sample
from torchrl_srl.envs.constants import STATE_KEY
from torchrl_srl.methods.updater import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.agent import run_env_kwargs
from torchrl_srl.training.evaluation import Evaluator
from torchrl_srl.training.factory import make_env

CONFIG_DIR = Path(__file__).resolve().parents[1] / "recipes" / "config"
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
PARTS = ("evaluation", "diagnostics", "updates")


class Stopwatch:
    """Seconds per named part on every clock, one entry per round."""

    def __init__(self) -> None:
        self.times = {clock: {part: [] for part in PARTS} for clock in CLOCKS}

    def time(self, part, work):
        starts = {clock: read() for clock, read in CLOCKS.items()}
        work()
        for clock, read in CLOCKS.items():
            self.times[clock][part].append(read() - starts[clock])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--fill", type=int, default=5000, help="env steps stored before timing")
    parser.add_argument("--updates", type=int, default=256, help="alt updates per round")
    args = parser.parse_args()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        cfg = compose(config_name="alt_torcs")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    modalities = tuple(cfg.env.modalities)
    kwargs = run_env_kwargs(cfg)
    cars = 8
    fill_env = make_env(
        track=cfg.env.train_track, num_envs=cars, modalities=modalities, seed=0, **kwargs
    )
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(cfg.buffer.capacity))
    start = time.perf_counter()
    steps = fill_env.rollout(
        args.fill // cars, RandomPolicy(fill_env.action_spec), break_when_any_done=False
    )
    buffer.extend(steps.reshape(-1))
    print(f"filled the buffer with {len(buffer)} steps in {time.perf_counter() - start:.1f} s")

    model = make_srl_model(modalities, embedding_dim=cfg.model.embedding_dim)
    updater = Updater(
        model,
        "alt",
        terms=list(cfg.srl.terms),
        srl_coef=cfg.srl.srl_coef,
        gamma=cfg.rl.gamma,
        lr=cfg.optim.lr,
        target_update_interval=cfg.rl.target_update_interval,
        alt_phase_updates=cfg.srl.alt_phase_updates,
        reward_scale=cfg.rl.reward_scale,
    )

    def make_eval_env(track):
        return make_env(track=track, num_envs=1, modalities=modalities, **kwargs)

    evaluator = Evaluator(
        model, make_eval_env, list(cfg.env.test_tracks), steps=cfg.eval.steps, epsilon=0.05
    )
    evaluator.model.load_state_dict(model.state_dict())
    embedding_key = evaluator.model.encoder.out_keys[0]
    watch = Stopwatch()
    kept = {}

    def evaluate():
        for track, env in evaluator.envs.items():
            rollout = evaluator.rollout(env)
            rollout["next", "reward"].mean().item()
            kept[track] = rollout.select(embedding_key, STATE_KEY)

    @torch.no_grad()
    def diagnose():
        sample = replay_sample(buffer, cfg.eval.diagnostics_samples)
        diagnose_rollouts(evaluator.model.encoder, sample, kept)

    for _ in range(args.rounds):
        watch.time("evaluation", evaluate)
        watch.time("diagnostics", diagnose)
        watch.time("updates", lambda: updater.run(buffer, args.updates, cfg.buffer.batch_size))
        print({part: round(t[-1], 3) for part, t in watch.times["wall"].items()}, flush=True)
    evaluator.close()
    fill_env.close()

    interval_updates = cfg.eval.interval_steps * cfg.buffer.sample_reuse / cfg.buffer.batch_size
    print(
        f"medians over {args.rounds} rounds; evaluation: 3 tracks x {cfg.eval.steps} steps; "
        f"diagnostics: {cfg.eval.diagnostics_samples} training samples; interval: "
        f"{interval_updates:.0f} alt updates + evaluation + diagnostics"
    )
    print(
        f"{'clock':>5} {'eval s':>8} {'diag s':>7} {'update ms':>9} {'diag/eval':>9} {'share':>7}"
    )
    for clock, parts in watch.times.items():
        median = {part: statistics.median(t) for part, t in parts.items()}
        per_update_s = median["updates"] / args.updates
        interval_s = median["evaluation"] + median["diagnostics"] + interval_updates * per_update_s
        print(
            f"{clock:>5} {median['evaluation']:>8.2f} {median['diagnostics']:>7.3f} "
            f"{per_update_s * 1e3:>9.1f} {median['diagnostics'] / median['evaluation']:>9.4f} "
            f"{median['diagnostics'] / interval_s:>7.4f}"
        )


if __name__ == "__main__":
    main()
