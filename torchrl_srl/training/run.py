"""The state of one training run and its steps: what :func:`~torchrl_srl.training.loop.train`
calls in the order of the paper's protocol.

A :class:`Run` builds (or, with ``cfg.resume``, restores) everything a run owns: the training
env, the agent (:mod:`~torchrl_srl.training.agent`), the replay buffer, the update schedule,
the evaluator and the best parameters so far, the checkpointer, the TensorBoard logger, the
progress bar and the counters a checkpoint keeps. Its methods are the protocol's steps; as a
context manager it turns SIGINT/SIGTERM into a request to stop at the next safe point and
closes what it opened.
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tqdm.contrib.logging import logging_redirect_tqdm

from torchrl_srl._torchrl_private import fast_paths
from torchrl_srl.diagnostics import replay_sample
from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.methods.updater import calibrate_qfix_coef
from torchrl_srl.modules.actor_critic import LOC_KEY, SCALE_KEY
from torchrl_srl.objectives import calibrate_coefficients, embedding_gradient_norms
from torchrl_srl.training.agent import (
    dynamic_settings,
    make_agent,
    replay_transform,
    run_env_kwargs,
)
from torchrl_srl.training.checkpoint import Checkpointer, rng_state, set_rng_state
from torchrl_srl.training.collection import make_collector
from torchrl_srl.training.env_rng import EnvGenerators
from torchrl_srl.training.evaluation import BestParameters, Evaluator
from torchrl_srl.training.factory import available_modalities, make_env
from torchrl_srl.training.interrupts import StopRequest
from torchrl_srl.training.progress import Progress
from torchrl_srl.training.resume import (
    ResumableTensorboardLogger,
    prepare_run_dir,
    trim_records,
)

log = logging.getLogger(__name__)

#: Policy outputs the collector writes; stale as soon as the networks change, so not stored.
POLICY_OUTPUTS = ("embedding", "action_value", "chosen_action_value", LOC_KEY, SCALE_KEY)


def episode_records(batch: TensorDictBase, env_steps: int) -> list[dict[str, float]]:
    """Mean reward and length of each complete episode in a collected chunk.

    An episode cut by the end of the budget is not a training episode of its own and is left out.
    """
    traj_ids = batch.get(("collector", "traj_ids"))
    rewards = batch.get(("next", "reward")).reshape(traj_ids.shape)
    done = batch.get(("next", "done")).reshape(traj_ids.shape)
    records = []
    for traj in traj_ids.unique(sorted=True).tolist():
        mask = traj_ids == traj
        if not done[mask][-1]:
            continue
        records.append(
            {
                "env_steps": env_steps,
                "length": int(mask.sum()),
                "mean_reward": rewards[mask].mean().item(),
                "total_reward": rewards[mask].sum().item(),
            }
        )
    return records


class Run:
    """One training run in ``run_dir``, built from ``cfg`` (or restored from its latest
    checkpoint with ``cfg.resume``): its env, agent, replay, evaluator, checkpointer, logger and
    counters. The caller holds the run directory's lock."""

    def __init__(self, cfg: DictConfig, run_dir: Path) -> None:
        self.cfg, self.run_dir = cfg, run_dir
        prepare_run_dir(cfg, run_dir)
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)

        # --- environment (unknown tracks and backends fail here, before any collection) ------
        env_kwargs = run_env_kwargs(cfg)
        self.env = make_env(
            track=cfg.env.train_track,
            num_envs=cfg.env.num_envs,
            modalities=tuple(cfg.env.modalities),
            seed=cfg.seed,
            **env_kwargs,
        )
        self.modalities = available_modalities(self.env, tuple(cfg.env.modalities))

        # --- agent, replay, evaluation ---------------------------------------------------------
        # rl trains no SRL term: a c_i table (shared by a grid's runs) has nothing to weigh.
        no_table = isinstance(cfg.srl.coefs, str) or cfg.method == "rl" or not cfg.srl.terms
        self.coefs = None if no_table else dict(cfg.srl.coefs)
        self.qfix_auto = cfg.method == "alt" and cfg.srl.qfix_coef == "auto"
        self.model, self.updater, explore, eval_policy = make_agent(
            cfg, self.env, self.modalities, self.coefs
        )
        if cfg.srl.coefs == "dynamic" and self.updater.sim_loss.terms:
            self.updater.scale_dynamically(**dynamic_settings(cfg))  # after the first calibration
        # The exploration rate logged: none where the policy explores by itself (SAC's entropy).
        self.epsilon = None if self.updater.explores_by_policy else cfg.rl.epsilon
        self.schedule = UpdateSchedule(cfg.buffer.sample_reuse, cfg.buffer.batch_size)
        self.replay_buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(cfg.buffer.capacity, device=cfg.device),
            transform=replay_transform(cfg),
        )
        samples = cfg.eval.diagnostics_samples
        self.evaluator = Evaluator(
            self.model,
            lambda track: make_env(
                track=track, num_envs=1, modalities=self.modalities, **env_kwargs
            ),
            list(cfg.env.test_tracks),
            steps=cfg.eval.steps,
            epsilon=cfg.eval.epsilon,
            training_sample=functools.partial(replay_sample, self.replay_buffer, samples)
            if samples
            else None,
            make_policy=eval_policy,
        )
        self.best = BestParameters()

        # --- counters and checkpoints ----------------------------------------------------------
        self.counters: dict[str, Any] = dict(
            env_steps=0,
            episodes=0,
            calibrated=cfg.method == "rl" or (self.coefs is not None and not self.qfix_auto),
            next_eval=cfg.eval.interval_steps,
            next_checkpoint=cfg.checkpoint.interval_steps,
        )
        self.env_rngs = EnvGenerators(self.env, self.evaluator.envs.values())
        self.checkpointer = Checkpointer(
            run_dir,
            {
                "updater": self.updater,
                "schedule": self.schedule,
                "best": self.best,
                "env_rngs": self.env_rngs,
            },
            replay_buffer=self.replay_buffer,
            include_replay_buffer=cfg.checkpoint.include_replay_buffer,
        )
        # Empty when the run starts over: then it goes on exactly as a fresh run of its seed.
        restored = self._restore() if cfg.resume else {}
        self.counters.update(restored)
        if restored:
            log.info("resumed at %d env steps, %d updates", self.step, self.updater.num_updates)
        # Events of an earlier process after the checkpoint are hidden: this one logs them again.
        self.logger = ResumableTensorboardLogger(
            run_dir / "tb", purge_step=self.step + 1 if cfg.resume else None
        )

        # --- collection --------------------------------------------------------------------------
        # The collector's set-up draws from the global RNG (it probes the policy); an
        # uninterrupted run made those draws at its start, so a resumed one goes on from the
        # checkpoint's state.
        rng_before_collector = rng_state()
        # Chunks of whole episodes (the paper's "after each episode" for one car). Uniform random
        # actions first (counted from the run's start, so not again on resume): an untrained
        # greedy policy whose argmax happens to be "brake" never moves the car, and standing
        # still earns exactly 0, so Q-learning would get no signal to drive at all.
        self.collector = make_collector(
            self.env,
            explore,
            init_random_frames=max(cfg.collector.init_random_steps - self.step, 0),
            device=cfg.device,
            torchrl_fast_paths=fast_paths(cfg),
        )
        if restored:
            set_rng_state(rng_before_collector)
        self.env_rngs.collector_started()
        self.progress = Progress(
            total_steps=cfg.total_steps,
            done_steps=self.step,
            eval_interval=cfg.eval.interval_steps,
            steps_per_eval=cfg.eval.steps * len(cfg.env.test_tracks),
            enabled=cfg.logger.progress_bar,
        )
        self.checkpoint_due_s = time.monotonic() + cfg.checkpoint.interval_minutes * 60
        self.collect_s = 0.0  # the last chunk's collection time
        self._interrupts = contextlib.ExitStack()
        self.stop = StopRequest()
        self._log_start()

    # --- the protocol's steps, in order -----------------------------------------------------------

    @property
    def step(self) -> int:
        """Env steps collected so far."""
        return self.counters["env_steps"]

    @property
    def finished(self) -> bool:
        return self.step >= self.cfg.total_steps

    def chunks(self) -> Iterator[TensorDictBase]:
        """The collected chunks of whole episodes until ``total_steps``, the last one cut to it,
        without the policy's outputs."""
        if self.finished:  # resuming a finished run
            return
        collect_start = time.perf_counter()
        for batch in self.collector:
            batch = batch[: self.cfg.total_steps - self.step].exclude(*POLICY_OUTPUTS)
            self.collect_s = time.perf_counter() - collect_start
            self.env_rngs.chunk_collected()
            yield batch
            collect_start = time.perf_counter()

    def store(self, batch: TensorDictBase) -> None:
        """The chunk into replay; its complete episodes into the records, the progress bar and
        the best parameters so far."""
        self.replay_buffer.extend(batch)
        self.counters["env_steps"] += batch.numel()
        records = self._log_episodes(batch)
        self.progress.collected(batch.numel(), [r["mean_reward"] for r in records])
        rate = batch.numel() / max(self.collect_s, 1e-9)
        self.logger.log_scalar("time/env_steps_per_s", rate, self.step)

    def update(self, new_steps: int) -> None:
        """The updates the schedule owes for ``new_steps`` new transitions (K * N_new / k), the
        c_i calibrated first if they are still to be."""
        cfg, step = self.cfg, self.step
        update_start = time.perf_counter()
        # Transitions count towards updates once the first buffer.min_size are stored, so the
        # total is K * (total_steps - min_size) / k whatever the episode boundaries.
        counted = step - max(cfg.buffer.min_size, step - new_steps)
        owed = self.schedule.updates_for(max(counted, 0))
        metrics = {}
        if owed:
            if not self.counters["calibrated"]:
                self._calibrate()
                self.counters["calibrated"] = True
            metrics = self.updater.run(self.replay_buffer, owed, cfg.buffer.batch_size)
        update_s = time.perf_counter() - update_start
        for key, value in metrics.items():
            self.logger.log_scalar(f"train/{key}", value, step=step)
        if self.epsilon is not None:
            self.logger.log_scalar("train/epsilon", self.epsilon, step=step)
        if owed and update_s > 0:
            self.logger.log_scalar("time/updates_per_s", owed / update_s, step=step)

    def evaluation_due(self) -> bool:
        """Every ``eval.interval_steps`` env steps, and at the end."""
        return self.step >= self.counters["next_eval"] or self.finished

    def evaluate(self) -> None:
        """The best parameters so far on the test tracks: into ``eval.jsonl`` and TensorBoard."""
        cfg, step = self.cfg, self.step
        self.progress.evaluating()
        evaluation = self.evaluator(self.best.state, self.model)
        self.progress.evaluated()
        interval = cfg.eval.interval_steps
        self.counters["next_eval"] = (step // interval + 1) * interval
        results = evaluation.mean_reward
        for tag, value in evaluation.diagnostics.scalars(cfg.env.train_track).items():
            self.logger.log_scalar(tag, value, step=step)
        with open(self.run_dir / "eval.jsonl", "a") as f:
            for track, mean_reward in results.items():
                self.logger.log_scalar(f"eval/{track}/mean_reward", mean_reward, step=step)
                record = {
                    "env_steps": step,
                    "track": track,
                    "train_track": cfg.env.train_track,
                    "method": cfg.method,
                    "run": str(self.run_dir),
                    "mean_reward": mean_reward,
                    "best_train_mean_reward": self.best.best_mean_reward,
                    "diagnostics": evaluation.diagnostics.record(track),
                }
                if self.updater.dynamic is not None:  # the c_i the dynamic scaling has reached
                    record["coefs"] = self.updater.sim_loss.coefs()
                f.write(json.dumps(record) + "\n")
        log.info("eval at %d steps: %s", step, {k: round(v, 3) for k, v in results.items()})
        if not all(math.isfinite(v) for v in results.values()):
            raise FloatingPointError(f"non-finite evaluation results at {step} steps: {results}")

    def checkpoint_due(self) -> bool:
        """Every ``checkpoint.interval_steps`` env steps or ``checkpoint.interval_minutes``, at
        the end and when asked to stop: a chunk ends with whole episodes, updated on and
        evaluated, the safe point to stop at and to checkpoint at."""
        return (
            self.step >= self.counters["next_checkpoint"]
            or self.finished
            or self.stop_requested
            or time.monotonic() >= self.checkpoint_due_s
        )

    def checkpoint(self) -> None:
        interval = self.cfg.checkpoint.interval_steps
        self.counters["next_checkpoint"] = (self.step // interval + 1) * interval
        self.checkpointer.save(self.step, self.counters)
        self.checkpoint_due_s = time.monotonic() + self.cfg.checkpoint.interval_minutes * 60

    @property
    def stop_requested(self) -> bool:
        return self.stop.signal is not None

    def save_final_model(self) -> None:
        """``model.pt``, unless the run was asked to stop before its end."""
        if not self.stop_requested:
            torch.save(self.model.state_dict(), self.run_dir / "model.pt")

    def summary(self) -> dict[str, Any]:
        """The final counters, what :func:`~torchrl_srl.training.loop.train` returns."""
        return {
            **self.counters,
            "num_updates": self.updater.num_updates,
            "run_dir": str(self.run_dir),
            "stopped_by": self.stop.signal.name if self.stop_requested else None,
        }

    # --- until closed: SIGINT/SIGTERM are requests to stop, log lines go through the bar ----------

    def __enter__(self) -> Run:
        self._interrupts.enter_context(self.stop)
        self._interrupts.enter_context(logging_redirect_tqdm())
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._interrupts.close()
        self.progress.close()
        self.logger.experiment.flush()
        self.collector.shutdown()
        self.evaluator.close()

    # --- helpers ------------------------------------------------------------------------------------

    def _log_start(self) -> None:
        cfg = self.cfg
        log.info("run directory: %s", self.run_dir)
        # What the run is about, whatever the recipe's name says: the recipes default to the
        # stand-in.
        log.info(
            "%s on %s: train on %s, test on %s, sensors %s",
            cfg.method,
            "real TORCS" if cfg.env.backend == "torcs" else f"the {cfg.env.backend} stand-in",
            cfg.env.train_track,
            ", ".join(cfg.env.test_tracks),
            "+".join(self.modalities),
        )

    def _restore(self) -> dict[str, Any]:
        """Load the newest checkpoint that verifies and cut the records (and the newer
        checkpoints, damaged) back to it; its counters. With none, the run starts over: no
        records, no counters."""
        checkpointer, cfg, run_dir = self.checkpointer, self.cfg, self.run_dir
        latest = checkpointer.latest()
        if latest is None:
            log.warning("%s has no checkpoint that verifies: the run starts over", run_dir)
            checkpointer.discard_newer(None)
            trim_records(run_dir, 0)
            (run_dir / "model.pt").unlink(missing_ok=True)
            return {}
        counters = checkpointer.load(latest)
        checkpointer.discard_newer(latest)
        if cfg.total_steps < counters["env_steps"]:
            raise ValueError(
                f"total_steps={cfg.total_steps} is below the {counters['env_steps']} env steps "
                f"the run's checkpoint has already collected"
            )
        trim_records(run_dir, counters["env_steps"])
        if cfg.total_steps > counters["env_steps"]:
            # An extended run's earlier final model is not final any more.
            (run_dir / "model.pt").unlink(missing_ok=True)
        return counters

    def _calibrate(self) -> None:
        """The c_i by the paper's rule (unless given) and, for ``srl.qfix_coef=auto``, c_Qfix,
        on the first replay batches."""
        cfg, updater, step = self.cfg, self.updater, self.step
        batches = [updater.sample(self.replay_buffer, cfg.buffer.batch_size) for _ in range(8)]
        if self.coefs is None and updater.sim_loss.terms:
            chosen = calibrate_coefficients(updater.sim_loss, batches, printer=log.info)
            updater.set_coefs(chosen)
            if updater.dynamic is not None:  # its averages start at the calibration's norms
                updater.dynamic.seed(embedding_gradient_norms(updater.sim_loss, batches))
            for name, value in chosen.items():
                self.logger.log_scalar(f"calibration/c_{name}", value, step=step)
        if self.qfix_auto:
            # The drift Q-fix counters is that of a whole SRL phase (srl.alt_phase_updates).
            experiences = updater.sample(
                self.replay_buffer, cfg.srl.alt_phase_updates * cfg.buffer.batch_size
            )
            qfix_coef, rl_norm, qfix_norm = calibrate_qfix_coef(
                updater, experiences, cfg.buffer.batch_size
            )
            log.info(
                "c_Qfix = %.4g (|dL_RL/ds| %.4g, |dL_Qfix/ds| %.4g)", qfix_coef, rl_norm, qfix_norm
            )
            updater.set_coefs({}, qfix_coef=qfix_coef)
            self.logger.log_scalar("calibration/c_qfix", qfix_coef, step=step)

    def _log_episodes(self, batch: TensorDictBase) -> list[dict[str, Any]]:
        """Record the chunk's complete episodes (file, TensorBoard, best parameters); returns
        them."""
        cfg, step = self.cfg, self.step
        records = episode_records(batch, step)
        with open(self.run_dir / "episodes.jsonl", "a") as f:
            for record in records:
                record.update(
                    track=cfg.env.train_track,
                    run=str(self.run_dir),
                    method=cfg.method,
                    episode=self.counters["episodes"],
                )
                self.counters["episodes"] += 1
                f.write(json.dumps(record) + "\n")
                self.best.offer(self.model, record["mean_reward"])
                self.logger.log_scalar("train/episode_mean_reward", record["mean_reward"], step)
                self.logger.log_scalar("train/episode_reward", record["total_reward"], step)
                self.logger.log_scalar("train/episode_length", record["length"], step)
        return records
