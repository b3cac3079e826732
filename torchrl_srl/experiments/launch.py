"""Running a grid's pending runs through Hydra's configured launcher (``hydra/launcher=...``).

:func:`launch_pending` runs in ``recipes/reproduce.py``'s main process: it expands the grid,
writes the folder's manifest, and hands every run that is not complete to the launcher the way
Hydra's own sweeper does (one job per run, each job the same app with ``run_id=<run>`` added),
the shared dataset first. :func:`run_one` is what such a job does: the plain recipe run. Each
run writes only its own directory and marks itself complete last (``model.pt``), so a launch
killed at any point loses no finished run; launching again skips those and resumes the rest.
"""

from __future__ import annotations

import datetime
import logging
from collections.abc import Callable
from pathlib import Path

from hydra import compose
from hydra._internal.callbacks import Callbacks
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.plugins import Plugins
from hydra.types import HydraContext
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from torchrl_srl.errors import input_errors, refuse_undeclared_keys
from torchrl_srl.experiments.coefs import (
    SETTING,
    load_coefs_table,
    setting_table,
    table_name,
    table_record,
    with_shared_coefs,
)
from torchrl_srl.experiments.grid import (
    DATASET_ID,
    PRETRAIN_RECIPE,
    RunSpec,
    expand_grid,
    folder_name,
)
from torchrl_srl.experiments.launcher_watch import LauncherWatch, mark_launcher
from torchrl_srl.experiments.manifest import write_manifest
from torchrl_srl.experiments.status import RunState, job_overrides, run_state
from torchrl_srl.run_lock import RunLock, RunLocked, describe, holder_of

log = logging.getLogger(__name__)


def grid_of(cfg: DictConfig, config_dir: Path) -> tuple[Path, str, list[RunSpec]]:
    """(results root, budget name, runs) of a reproduce config."""
    budget = HydraConfig.get().runtime.choices["budget"]
    root = Path(to_absolute_path(cfg.results_root))
    variants = None if cfg.variants is None else list(cfg.variants)
    tracks = None if cfg.train_tracks is None else list(cfg.train_tracks)
    runs = expand_grid(
        config_dir,
        cfg.experiment,
        seeds=cfg.seeds,
        budget=budget,
        results_root=root,
        variants=variants,
        train_tracks=tracks,
        tracks=cfg.track_set,
        modalities=_modalities(cfg),
    )
    return root, budget, runs


def _modalities(cfg: DictConfig) -> list[str] | None:
    return None if cfg.modalities is None else list(cfg.modalities)


def shared_table(cfg: DictConfig, config_dir: Path) -> tuple[str, DictConfig] | None:
    """(name, values) of the c_i table the experiment's runs share: the table of the launch's
    track set and sensors (``coefs: setting``), or None (``coefs: null``: each run calibrates
    its own)."""
    choice = cfg.experiment.get("coefs")
    if choice is None:
        return None
    if choice != SETTING:
        raise ValueError(
            f"experiment {cfg.experiment.name!r} has coefs={choice!r}: expected "
            f"{SETTING!r} (the table of the launch's track_set and modalities) or null"
        )
    name = setting_table(config_dir, cfg.track_set, _modalities(cfg))
    return name, load_coefs_table(config_dir, name)


#: What a job returns when ``stop_by`` leaves it too little time to start.
NOT_STARTED = "not started"
#: What a job returns when another trainer holds its run.
LOCKED = "locked"


def _trained_elsewhere(root: Path, run: RunSpec) -> bool:
    """Whether another trainer holds ``run``'s lock now; says who, in one line."""
    holder = holder_of(root / run.run_id)
    if holder is not None:
        log.info("skipping %s: it is being trained by %s", run.run_id, describe(holder))
    return holder is not None


def deadline(cfg: DictConfig) -> tuple[datetime.datetime, float] | None:
    """(``stop_by``, ``run_minutes``) of a reproduce config, or None without ``stop_by``.

    ``stop_by``: local time as ``HH:MM`` (today) or ``YYYY-MM-DDTHH:MM``; ``run_minutes``: the
    longest a run of this launch takes. A job whose run would end after ``stop_by`` does not
    start, so that a launch cut off at a known time leaves no run half done.
    """
    stop_by, minutes = cfg.get("stop_by"), cfg.get("run_minutes")
    if stop_by is None:
        return None
    text = str(stop_by)
    try:
        if len(text) <= 5:
            clock = datetime.time.fromisoformat(text)
            when = datetime.datetime.combine(datetime.date.today(), clock)
        else:
            when = datetime.datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(
            f"stop_by={text!r}: expected a local time as HH:MM or YYYY-MM-DDTHH:MM"
        ) from None
    if isinstance(minutes, bool) or not isinstance(minutes, int | float) or not minutes > 0:
        raise ValueError(
            f"stop_by needs run_minutes, the longest a run takes in minutes (a number > 0), "
            f"got run_minutes={minutes!r}"
        )
    return when, float(minutes)


def too_late_to_start(cfg: DictConfig, now: datetime.datetime | None = None) -> bool:
    """Whether a run started ``now`` would end after the config's ``stop_by``."""
    limit = deadline(cfg)
    if limit is None:
        return False
    when, minutes = limit
    now = now or datetime.datetime.now()
    return now + datetime.timedelta(minutes=minutes) > when


def launch_pending(cfg: DictConfig, task_function: Callable, config_dir: Path) -> None:
    """Launch every run of the grid that is not complete; raises naming the runs that failed."""
    hydra = HydraConfig.get()
    with input_errors():  # a bad argument fails in a few lines, before anything is written
        refuse_undeclared_keys(hydra.job.config_name, list(hydra.overrides.task))
        deadline(cfg)
        table = shared_table(cfg, config_dir)  # as does a setting without its c_i table
        root, budget, runs = grid_of(cfg, config_dir)
    folder = root / folder_name(cfg.experiment.name, budget, cfg.track_set)
    write_manifest(
        folder,
        root,
        cfg.experiment,
        runs,
        budget=budget,
        seeds=cfg.seeds,
        modalities=_modalities(cfg),
        track_set=cfg.track_set,
        coefs_table=None if table is None else table_record(*table),
    )
    pending = [run for run in runs if run_state(root, run) is not RunState.COMPLETE]
    pending = [run for run in pending if not _trained_elsewhere(root, run)]
    log.info(
        "%s: %d runs, %d complete, %d to launch into %s",
        folder.name,
        len(runs),
        len(runs) - len(pending),
        len(pending),
        root,
    )
    launcher = _configured_launcher(cfg, task_function)
    mark_launcher()  # the jobs die with this process
    # Each job composes this app again: its log directory must not take a new ${now:}.
    task_overrides = [
        *HydraConfig.get().overrides.task,
        f"hydra.sweep.dir='{HydraConfig.get().runtime.output_dir}'",
    ]
    # The shared dataset must exist before any run that pre-trains on it starts.
    stages = [
        [run for run in pending if run.variant == DATASET_ID],
        [run for run in pending if run.variant != DATASET_ID],
    ]
    failed: list[str] = []
    not_started: list[str] = []
    launched = 0
    for stage in stages:
        if not stage:
            continue
        if failed:  # the dataset failed: the pre-training runs cannot start
            failed.extend(run.run_id for run in stage)
            break
        results = launcher.launch(
            [[*task_overrides, f"run_id={run.run_id}"] for run in stage],
            initial_job_idx=launched,
        )
        launched += len(stage)
        for run, result in zip(stage, results, strict=True):
            try:
                returned = result.return_value  # re-raises the job's exception
            except Exception as error:
                log.error("run %s failed: %r", run.run_id, error)
                failed.append(run.run_id)
            else:
                if returned == NOT_STARTED:
                    not_started.append(run.run_id)
                elif returned == LOCKED:
                    log.info("run %s skipped: another trainer took it meanwhile", run.run_id)
    if not_started:
        log.info(
            "%d runs not started: they would end after stop_by=%s (run_minutes=%s): %s",
            len(not_started),
            cfg.stop_by,
            cfg.run_minutes,
            not_started,
        )
    if failed:
        raise RuntimeError(
            f"{len(failed)} of {len(pending)} launched runs failed: {failed} (their logs are "
            f"under {HydraConfig.get().runtime.output_dir}); launch again to retry them"
        )


def _configured_launcher(cfg: DictConfig, task_function: Callable):
    """The ``hydra/launcher`` of this app, set up as Hydra's BasicSweeper sets it up."""
    hydra_cfg = HydraConfig.get()
    master = OmegaConf.create(
        {
            **OmegaConf.to_container(cfg),
            "hydra": OmegaConf.to_container(hydra_cfg),
        }
    )
    master.hydra.sweep.dir = hydra_cfg.runtime.output_dir
    context = HydraContext(
        config_loader=GlobalHydra.instance().config_loader(), callbacks=Callbacks(master)
    )
    return Plugins.instance().instantiate_launcher(
        hydra_context=context, task_function=task_function, config=master
    )


def run_one(cfg: DictConfig, config_dir: Path) -> str:
    """The job for ``cfg.run_id``: its recipe run, with the experiment's shared c_i, holding the
    run's lock and watching the launcher (:class:`LauncherWatch`). Returns :data:`NOT_STARTED`
    where ``stop_by`` leaves the run too little time or the launcher is gone, :data:`LOCKED`
    where another trainer holds the run, else ``"done"``."""
    watch = LauncherWatch()
    if watch.launcher_gone():
        log.info("%s not started: its launcher (pid %d) is gone", cfg.run_id, watch.launcher)
        return NOT_STARTED
    if too_late_to_start(cfg):
        log.info("%s not started: it would end after stop_by=%s", cfg.run_id, cfg.stop_by)
        return NOT_STARTED
    root, _, runs = grid_of(cfg, config_dir)
    by_id = {run.run_id: run for run in runs}
    if cfg.run_id not in by_id:
        raise ValueError(f"run_id {cfg.run_id!r} is not a run of this grid: {sorted(by_id)}")
    spec = by_id[cfg.run_id]
    try:
        # Held before job_overrides, which clears a checkpoint-less run's records.
        with watch, RunLock(root / spec.run_id):
            _run_job(cfg, config_dir, root, spec)
    except RunLocked as locked:
        log.info("%s skipped: %s", spec.run_id, locked)
        return LOCKED
    return "done"


def _run_job(cfg: DictConfig, config_dir: Path, root: Path, spec: RunSpec) -> None:
    # The recipe sees the config groups this app sees (a hydra.searchpath adds budgets).
    searchpath = ",".join(f"'{p}'" for p in HydraConfig.get().searchpath)
    run_cfg = compose(
        config_name=spec.recipe,
        overrides=[
            *job_overrides(root, spec),
            "logger.progress_bar=false",  # a job's log is a file, not a terminal
            f"hydra.searchpath=[{searchpath}]",
        ],
    )
    table = shared_table(cfg, config_dir)
    if table is not None and run_cfg.method != "rl":  # rl trains no term a table weighs
        name, values = table
        observed = table_name(cfg.track_set, run_cfg.env.modalities)
        if observed != name:  # a budget or variant set env.modalities, not the launch
            raise ValueError(
                f"run {cfg.run_id} observes {list(run_cfg.env.modalities)}, but the launch's "
                f"c_i table is {name}: launch with modalities=[...] set to its sensors"
            )
        run_cfg = with_shared_coefs(run_cfg, values, name)
    run_dir = Path(run_cfg.run_dir)
    # Imported here: the launching process never trains, and stays light to start.
    from torchrl_srl.training.loop import train
    from torchrl_srl.training.pretraining import collect_dataset, pretrain_and_train

    if spec.variant == DATASET_ID:
        collect_dataset(run_cfg, run_dir)
    elif spec.recipe == PRETRAIN_RECIPE:
        pretrain_and_train(run_cfg, run_dir)
    else:
        train(run_cfg, run_dir)
