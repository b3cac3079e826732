"""One training run of the paper's protocol (§III-IV): collect, store, update, evaluate, save.

:func:`train` is what every recipe calls with its Hydra config. In order: after each collected
chunk (``env.num_envs`` complete episodes, i.e. the paper's "after each episode" for one car)
the transitions enter the replay buffer, and :class:`~torchrl_srl.methods.UpdateSchedule`
decides the number of updates (K * N_new / k), which the method's
:class:`~torchrl_srl.methods.Updater` runs. Every ``eval.interval_steps`` env steps
the best parameters so far are evaluated on the test tracks; every ``checkpoint.interval_steps``
the run is checkpointed. ``resume=<run dir>`` continues a killed run from its latest checkpoint.

The run directory holds ``config.yaml`` (the resolved config), ``tb/`` (TensorBoard),
``episodes.jsonl`` and ``eval.jsonl`` (the records :func:`~torchrl_srl.experiments.track_scales`
aggregates), ``checkpoints/`` and, at the end, ``model.pt`` (the final model's state_dict).
"""

from __future__ import annotations

import contextlib
import functools
import json
import logging
import math
import operator
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tqdm.contrib.logging import logging_redirect_tqdm

from torchrl_srl._torchrl_private import fast_paths
from torchrl_srl.diagnostics import replay_sample
from torchrl_srl.envs.augmentation import RandomShift
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.methods.base import BaseUpdater
from torchrl_srl.methods.registry import METHODS
from torchrl_srl.methods.sac import SACUpdater
from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.methods.updater import calibrate_qfix_coef
from torchrl_srl.modules import make_srl_model
from torchrl_srl.modules.actor_critic import LOC_KEY, SCALE_KEY, make_sac_model
from torchrl_srl.modules.model import PAPER_RECONSTRUCTED
from torchrl_srl.objectives import (
    calibrate_coefficients,
    embedding_gradient_norms,
    supported_terms,
)
from torchrl_srl.run_lock import RunLock
from torchrl_srl.training.checkpoint import Checkpointer, rng_state, set_rng_state
from torchrl_srl.training.collection import make_collector
from torchrl_srl.training.env_rng import EnvGenerators
from torchrl_srl.training.evaluation import BestParameters, Evaluator
from torchrl_srl.training.factory import (
    available_modalities,
    make_env,
    make_exploration_policy,
)
from torchrl_srl.training.interrupts import StopRequest
from torchrl_srl.training.progress import Progress
from torchrl_srl.training.resume import (
    ResumableTensorboardLogger,
    prepare_run_dir,
    trim_records,
)
from torchrl_srl.training.validation import validate_config

log = logging.getLogger(__name__)

#: Policy outputs the collector writes; stale as soon as the networks change, so not stored.
_POLICY_OUTPUTS = ("embedding", "action_value", "chosen_action_value", LOC_KEY, SCALE_KEY)


def run_env_kwargs(cfg: DictConfig) -> dict[str, Any]:
    """The :func:`make_env` arguments every env of a run shares (all but track, cars, modalities
    and seed)."""
    rules = TerminationRules(
        grace_period_s=cfg.env.grace_period_s,
        stop_speed_mps=cfg.env.stop_speed_mps,
        max_episode_steps=cfg.env.max_episode_steps,
    )
    return dict(
        backend=cfg.env.backend,
        frame_skip=cfg.env.frame_skip,
        rules=rules,
        device=cfg.device,
        runoff_m=cfg.env.runoff_m,
        # Run directories saved before env.actions existed hold discrete-action runs.
        actions=cfg.env.get("actions", "discrete"),
        torchrl_fast_paths=fast_paths(cfg),
    )


def replay_transform(cfg: DictConfig) -> RandomShift | None:
    """What the updates' replay batches go through: DrQ's random shift of the pixels by up to
    ``buffer.random_shift`` pixels, or nothing (0, the paper's setting)."""
    # Run directories saved before buffer.random_shift existed shift nothing.
    pad = cfg.buffer.get("random_shift", 0)
    return RandomShift(pad) if pad else None


def _episode_records(batch, env_steps: int) -> list[dict[str, float]]:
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


def train(cfg: DictConfig, run_dir: str | Path) -> dict[str, Any]:
    """Run (or, with ``cfg.resume``, continue) one training run; returns its final counters.

    The run directory is locked for the whole run (:class:`RunLock`): ``RunLocked`` names the
    trainer that already holds it."""
    run_dir = Path(cfg.resume or run_dir)
    validate_config(cfg)
    with RunLock(run_dir):
        return _train(cfg, run_dir)


def _train(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    prepare_run_dir(cfg, run_dir)
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)

    # --- environments (unknown tracks and backends fail here, before any collection) ---------
    env_kwargs = run_env_kwargs(cfg)
    env = make_env(
        track=cfg.env.train_track,
        num_envs=cfg.env.num_envs,
        modalities=tuple(cfg.env.modalities),
        seed=cfg.seed,
        **env_kwargs,
    )
    modalities = available_modalities(env, tuple(cfg.env.modalities))

    # --- model, losses, optimiser -------------------------------------------------------------
    # rl trains no SRL term: a c_i table (shared by a grid's runs) has nothing to weigh.
    no_table = isinstance(cfg.srl.coefs, str) or cfg.method == "rl" or not cfg.srl.terms
    coefs = None if no_table else dict(cfg.srl.coefs)
    qfix_auto = cfg.method == "alt" and cfg.srl.qfix_coef == "auto"
    model, updater, explore, eval_policy = _make_agent(cfg, env, modalities, coefs)
    if cfg.srl.coefs == "dynamic" and updater.sim_loss.terms:
        updater.scale_dynamically(**dynamic_settings(cfg))  # after the first calibration
    schedule = UpdateSchedule(cfg.buffer.sample_reuse, cfg.buffer.batch_size)
    replay_buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(cfg.buffer.capacity, device=cfg.device),
        transform=replay_transform(cfg),
    )
    evaluator = Evaluator(
        model,
        lambda track: make_env(track=track, num_envs=1, modalities=modalities, **env_kwargs),
        list(cfg.env.test_tracks),
        steps=cfg.eval.steps,
        epsilon=cfg.eval.epsilon,
        training_sample=functools.partial(
            replay_sample, replay_buffer, cfg.eval.diagnostics_samples
        )
        if cfg.eval.diagnostics_samples
        else None,
        make_policy=eval_policy,
    )
    best = BestParameters()
    counters = dict(
        env_steps=0,
        episodes=0,
        calibrated=cfg.method == "rl" or (coefs is not None and not qfix_auto),
        next_eval=cfg.eval.interval_steps,
        next_checkpoint=cfg.checkpoint.interval_steps,
    )
    env_rngs = EnvGenerators(env, evaluator.envs.values())
    checkpointer = Checkpointer(
        run_dir,
        {"updater": updater, "schedule": schedule, "best": best, "env_rngs": env_rngs},
        replay_buffer=replay_buffer,
        include_replay_buffer=cfg.checkpoint.include_replay_buffer,
    )
    # Empty when the run starts over: then it goes on exactly as a fresh run of its seed.
    restored = _restore(checkpointer, cfg, run_dir) if cfg.resume else {}
    counters.update(restored)
    if restored:
        log.info("resumed at %d env steps, %d updates", counters["env_steps"], updater.num_updates)
    # Events of an earlier process after the checkpoint are hidden: this one logs them again.
    logger = ResumableTensorboardLogger(
        run_dir / "tb", purge_step=counters["env_steps"] + 1 if cfg.resume else None
    )
    # The collector's set-up draws from the global RNG (it probes the policy); an uninterrupted
    # run made those draws at its start, so a resumed one goes on from the checkpoint's state.
    rng_before_collector = rng_state()
    # Chunks of whole episodes (the paper's "after each episode" for one car). Uniform random
    # actions first (counted from the run's start, so not again on resume): an untrained greedy
    # policy whose argmax happens to be "brake" never moves the car, and standing still earns
    # exactly 0, so Q-learning would get no signal to drive at all.
    collector = make_collector(
        env,
        explore,
        init_random_frames=max(cfg.collector.init_random_steps - counters["env_steps"], 0),
        device=cfg.device,
        torchrl_fast_paths=fast_paths(cfg),
    )
    if restored:
        set_rng_state(rng_before_collector)
    env_rngs.collector_started()
    progress = Progress(
        total_steps=cfg.total_steps,
        done_steps=counters["env_steps"],
        eval_interval=cfg.eval.interval_steps,
        steps_per_eval=cfg.eval.steps * len(cfg.env.test_tracks),
        enabled=cfg.logger.progress_bar,
    )
    checkpoint_due_s = time.monotonic() + cfg.checkpoint.interval_minutes * 60
    log.info("run directory: %s", run_dir)
    # What the run is about, whatever the recipe's name says: the recipes default to the stand-in.
    log.info(
        "%s on %s: train on %s, test on %s, sensors %s",
        cfg.method,
        "real TORCS" if cfg.env.backend == "torcs" else f"the {cfg.env.backend} stand-in",
        cfg.env.train_track,
        ", ".join(cfg.env.test_tracks),
        "+".join(modalities),
    )
    # Until `finally`: SIGINT/SIGTERM are requests to stop, log lines go through the bar.
    interrupts = contextlib.ExitStack()
    stop = interrupts.enter_context(StopRequest())
    interrupts.enter_context(logging_redirect_tqdm())
    try:
        collect_start = time.perf_counter()
        unfinished = counters["env_steps"] < cfg.total_steps  # False: resuming a finished run
        for batch in collector if unfinished else ():
            remaining = cfg.total_steps - counters["env_steps"]
            batch = batch[:remaining].exclude(*_POLICY_OUTPUTS)
            collect_s = time.perf_counter() - collect_start
            env_rngs.chunk_collected()
            replay_buffer.extend(batch)
            counters["env_steps"] += batch.numel()
            step = counters["env_steps"]
            records = _log_episodes(batch, cfg, counters, best, model, logger, run_dir)
            progress.collected(batch.numel(), [r["mean_reward"] for r in records])

            update_start = time.perf_counter()
            # Transitions count towards updates once the first buffer.min_size are stored, so
            # the total is K * (total_steps - min_size) / k whatever the episode boundaries.
            counted = step - max(cfg.buffer.min_size, step - batch.numel())
            owed = schedule.updates_for(max(counted, 0))
            metrics = {}
            if owed:
                if not counters["calibrated"]:
                    _calibrate(cfg, updater, replay_buffer, coefs, qfix_auto, logger, step)
                    counters["calibrated"] = True
                metrics = updater.run(replay_buffer, owed, cfg.buffer.batch_size)
            update_s = time.perf_counter() - update_start
            for key, value in metrics.items():
                logger.log_scalar(f"train/{key}", value, step=step)
            if not isinstance(updater, SACUpdater):  # SAC explores by its policy's entropy
                logger.log_scalar("train/epsilon", cfg.rl.epsilon, step=step)
            logger.log_scalar("time/env_steps_per_s", batch.numel() / max(collect_s, 1e-9), step)
            if owed and update_s > 0:
                logger.log_scalar("time/updates_per_s", owed / update_s, step=step)

            finished = step >= cfg.total_steps
            if step >= counters["next_eval"] or finished:
                progress.evaluating()
                _evaluate(cfg, evaluator, best, model, logger, run_dir, step, updater)
                progress.evaluated()
                counters["next_eval"] = (
                    step // cfg.eval.interval_steps + 1
                ) * cfg.eval.interval_steps
            # A chunk ends with whole episodes, updated on and evaluated: the safe point
            # to stop at, and to checkpoint at by steps or by time.
            if (
                step >= counters["next_checkpoint"]
                or finished
                or stop.signal
                or time.monotonic() >= checkpoint_due_s
            ):
                counters["next_checkpoint"] = (
                    step // cfg.checkpoint.interval_steps + 1
                ) * cfg.checkpoint.interval_steps
                checkpointer.save(step, counters)
                checkpoint_due_s = time.monotonic() + cfg.checkpoint.interval_minutes * 60
            if finished or stop.signal:
                break
            collect_start = time.perf_counter()
        if stop.signal is None:
            torch.save(model.state_dict(), run_dir / "model.pt")
    finally:
        interrupts.close()
        progress.close()
        logger.experiment.flush()
        collector.shutdown()
        evaluator.close()
    stopped_by = stop.signal.name if stop.signal is not None else None
    return {
        **counters,
        "num_updates": updater.num_updates,
        "run_dir": str(run_dir),
        "stopped_by": stopped_by,
    }


def _restore(checkpointer: Checkpointer, cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    """Load the newest checkpoint that verifies and cut the records (and the newer checkpoints,
    damaged) back to it; its counters. With none, the run starts over: no records, no counters."""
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


def make_updater(
    cfg: DictConfig, model, method: str, coefs: dict | None, **overrides: Any
) -> BaseUpdater:
    """``method``'s updater on ``model`` (the class its registry entry names), with the settings
    ``cfg`` gives: the one place on-line training and pre-training build theirs.

    ``coefs``: the c_i (None: calibrated later); ``overrides``: settings in place of ``cfg``'s.
    """
    updater_class = METHODS.get(method).updater
    terms = [] if method == "rl" else supported_terms(cfg.srl.terms, model)
    settings = dict(
        terms=terms,
        probe=[t for t in cfg.srl.probe if t in terms],
        coefs=coefs,
        srl_coef=cfg.srl.srl_coef,
        gamma=cfg.rl.gamma,
        lr=cfg.optim.lr,
        betas=tuple(cfg.optim.betas),
        max_grad_norm=cfg.optim.max_grad_norm,
        # The learner's rewards are eq. (12) times this; replay and logs keep eq. (12).
        reward_scale=cfg.rl.reward_scale,
    )
    if issubclass(updater_class, SACUpdater):
        settings |= dict(tau=cfg.sac.tau, alpha_init=cfg.sac.alpha_init)
    else:
        settings |= dict(
            qfix_coef=1.0 if isinstance(cfg.srl.qfix_coef, str) else float(cfg.srl.qfix_coef),
            # Run directories saved before srl.qfix_actions existed held all action values.
            qfix_actions=cfg.srl.get("qfix_actions", "all"),
            target_update_interval=cfg.rl.target_update_interval,
            alt_phase_updates=cfg.srl.alt_phase_updates,
            trainable="q_head" if cfg.init.fixed_representation else "all",
            compile=cfg.compile,
            # Run directories saved before precision existed computed in fp32.
            precision=cfg.get("precision", "fp32"),
            torchrl_fast_paths=fast_paths(cfg),
        )
    return updater_class(model, method, **(settings | overrides))


def dynamic_settings(cfg: DictConfig) -> dict[str, int]:
    """``srl.coefs=dynamic``'s measurement interval and averaging horizon, in updates."""
    return dict(
        refresh_every=cfg.srl.dynamic.refresh_updates, horizon=cfg.srl.dynamic.horizon_updates
    )


def build_model(cfg: DictConfig, action_spec, modalities):
    """A run's model as initialised (``cfg.method``'s kind, on ``cfg.device``), and the model ->
    evaluation policy builder (None: the Evaluator's epsilon-greedy on the Q-network)."""
    if issubclass(METHODS.get(cfg.method).updater, SACUpdater):
        model = make_sac_model(
            modalities,
            action_spec,
            embedding_dim=cfg.model.embedding_dim,
            hidden=tuple(cfg.sac.hidden),
            reconstruct=[m for m in PAPER_RECONSTRUCTED if m in modalities],
        ).to(cfg.device)
        # Collection samples the actor's TanhNormal; evaluation takes its mean action.
        return model, operator.attrgetter("greedy_policy")
    return make_srl_model(modalities, embedding_dim=cfg.model.embedding_dim).to(cfg.device), None


def _make_agent(cfg: DictConfig, env, modalities, coefs):
    """``cfg.method``'s model, updater and exploration policy, and the model -> evaluation
    policy builder (None: the Evaluator's epsilon-greedy on the Q-network)."""
    model, eval_policy = build_model(cfg, env.action_spec, modalities)
    if cfg.init.model:
        _load_initial_model(cfg, model)
        log.info("initialised the model from %s", cfg.init.model)
    updater = make_updater(cfg, model, cfg.method, coefs)
    if eval_policy is not None:
        return model, updater, model.policy, eval_policy
    explore = make_exploration_policy(model.q_network, env.action_spec, cfg.rl.epsilon)
    return model, updater, explore, None


def _load_initial_model(cfg: DictConfig, model: torch.nn.Module) -> None:
    """``init.model`` into ``model``; a file saved from another model (e.g. pre-training's
    Q-network model for ``sac``) fails naming the file, the model expected and how they differ."""
    path = cfg.init.model
    state = torch.load(path, map_location=cfg.device)
    expected = f"a state_dict of the {type(model).__name__} of method {cfg.method!r}"
    if not isinstance(state, Mapping):
        raise ValueError(f"init.model={path!r}: expected {expected}, got a {type(state).__name__}")
    wanted = model.state_dict()

    def modules(keys) -> str:
        return ", ".join(sorted({key.split(".")[0] for key in keys})) or "none"

    lacking, extra = wanted.keys() - state.keys(), state.keys() - wanted.keys()
    if lacking or extra:
        raise ValueError(
            f"init.model={path!r}: expected {expected}, got one that lacks entries under "
            f"{modules(lacking)} and has entries under {modules(extra)} the model has not"
        )

    def shapes(entries) -> dict[str, tuple]:
        return {key: tuple(getattr(value, "shape", ())) for key, value in entries.items()}

    given, own = shapes(state), shapes(wanted)
    reshaped = [key for key in given if given[key] != own[key]]
    if reshaped:  # e.g. another model.embedding_dim
        first = reshaped[0]
        raise ValueError(
            f"init.model={path!r}: expected {expected}, got one whose entries under "
            f"{modules(reshaped)} have other shapes ({first}: {given[first]}, the model's "
            f"{own[first]})"
        )
    model.load_state_dict(state)


def _calibrate(cfg, updater, replay_buffer, coefs, qfix_auto, logger, step) -> None:
    batches = [updater.sample(replay_buffer, cfg.buffer.batch_size) for _ in range(8)]
    if coefs is None and updater.sim_loss.terms:
        chosen = calibrate_coefficients(updater.sim_loss, batches, printer=log.info)
        updater.set_coefs(chosen)
        if updater.dynamic is not None:  # its averages start at the calibration's norms
            updater.dynamic.seed(embedding_gradient_norms(updater.sim_loss, batches))
        for name, value in chosen.items():
            logger.log_scalar(f"calibration/c_{name}", value, step=step)
    if qfix_auto:
        # The drift Q-fix counters is that of a whole SRL phase (srl.alt_phase_updates).
        experiences = updater.sample(
            replay_buffer, cfg.srl.alt_phase_updates * cfg.buffer.batch_size
        )
        qfix_coef, rl_norm, qfix_norm = calibrate_qfix_coef(
            updater, experiences, cfg.buffer.batch_size
        )
        log.info(
            "c_Qfix = %.4g (|dL_RL/ds| %.4g, |dL_Qfix/ds| %.4g)", qfix_coef, rl_norm, qfix_norm
        )
        updater.set_coefs({}, qfix_coef=qfix_coef)
        logger.log_scalar("calibration/c_qfix", qfix_coef, step=step)


def _log_episodes(batch, cfg, counters, best, model, logger, run_dir) -> list[dict[str, Any]]:
    """Record the chunk's complete episodes (file, TensorBoard, best parameters); returns them."""
    records = _episode_records(batch, counters["env_steps"])
    with open(run_dir / "episodes.jsonl", "a") as f:
        for record in records:
            record.update(
                track=cfg.env.train_track,
                run=str(run_dir),
                method=cfg.method,
                episode=counters["episodes"],
            )
            counters["episodes"] += 1
            f.write(json.dumps(record) + "\n")
            best.offer(model, record["mean_reward"])
            step = counters["env_steps"]
            logger.log_scalar("train/episode_mean_reward", record["mean_reward"], step=step)
            logger.log_scalar("train/episode_reward", record["total_reward"], step=step)
            logger.log_scalar("train/episode_length", record["length"], step=step)
    return records


def _evaluate(cfg, evaluator, best, model, logger, run_dir, step, updater) -> None:
    evaluation = evaluator(best.state, model)
    results = evaluation.mean_reward
    for tag, value in evaluation.diagnostics.scalars(cfg.env.train_track).items():
        logger.log_scalar(tag, value, step=step)
    with open(run_dir / "eval.jsonl", "a") as f:
        for track, mean_reward in results.items():
            logger.log_scalar(f"eval/{track}/mean_reward", mean_reward, step=step)
            record = {
                "env_steps": step,
                "track": track,
                "train_track": cfg.env.train_track,
                "method": cfg.method,
                "run": str(run_dir),
                "mean_reward": mean_reward,
                "best_train_mean_reward": best.best_mean_reward,
                "diagnostics": evaluation.diagnostics.record(track),
            }
            if updater.dynamic is not None:  # the c_i the dynamic scaling has reached
                record["coefs"] = updater.sim_loss.coefs()
            f.write(json.dumps(record) + "\n")
    log.info("eval at %d steps: %s", step, {k: round(v, 3) for k, v in results.items()})
    if not all(math.isfinite(v) for v in results.values()):
        raise FloatingPointError(f"non-finite evaluation results at {step} steps: {results}")
