"""Continuing a run from its latest checkpoint (``resume=<run dir>``).

A resumed run is the same experiment: it keeps the run's saved ``config.yaml`` and may change
only what does not alter the experiment (:data:`RESUMABLE_KEYS`, :data:`RESUMABLE_PREFIXES`):
``total_steps`` to extend it, the logger, the thread count and the device. Whatever the run
recorded after its latest checkpoint is cut back (:func:`trim_records`, and TensorBoard's
``purge_step``), since the resumed process collects those steps again: after a kill at any
moment the records hold each episode and evaluation once.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf
from torch.utils.tensorboard import SummaryWriter
from torchrl.record.loggers import TensorboardLogger

from torchrl_srl.jsonl import numbered_records, read_records
from torchrl_srl.training.checkpoint import atomic_write_text

#: Settings a resume may change: they leave the experiment as it was.
RESUMABLE_KEYS = ("total_steps", "threads", "device", "resume", "run_dir")
RESUMABLE_PREFIXES = ("logger.",)
#: The run's line-per-record files, each record with the ``env_steps`` it was written at.
RECORD_FILES = ("episodes.jsonl", "eval.jsonl")
CONFIG_FILE = "config.yaml"

_MISSING = object()


def saved_config(run_dir: str | os.PathLike) -> DictConfig:
    """The config a run saved when it started; ``FileNotFoundError`` naming the directory."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.exists():
        raise FileNotFoundError(f"resume={str(run_dir)!r}: no {CONFIG_FILE} in that run directory")
    return OmegaConf.load(path)


def prepare_run_dir(cfg: DictConfig, run_dir: Path) -> None:
    """Check a resume (``cfg.resume``) against the run's saved config, then write ``cfg`` as the
    run's ``config.yaml``: atomically, since a resume trusts it, and without ``resume``, so that it
    describes the run."""
    if cfg.resume:
        check_resumable(saved_config(run_dir), cfg)
    run_dir.mkdir(parents=True, exist_ok=True)
    described = OmegaConf.merge(cfg, {"resume": None})
    atomic_write_text(run_dir / CONFIG_FILE, OmegaConf.to_yaml(described, resolve=True))


def check_resumable(saved: DictConfig, cfg: DictConfig) -> None:
    """Raise ``ValueError`` when ``cfg`` changes a setting of ``saved`` that a resume may not.

    The error names the first such key with the run's value and the given one.
    """
    if cfg.run_dir is not None and Path(cfg.run_dir).resolve() != Path(cfg.resume).resolve():
        raise ValueError(
            f"run_dir={cfg.run_dir!r} differs from resume={cfg.resume!r}: a resumed run "
            "continues in its own directory"
        )
    before, after = _leaves(saved), _leaves(cfg)
    for key in sorted(before.keys() | after.keys()):
        if _resumable(key):
            continue
        old, new = before.get(key, _MISSING), after.get(key, _MISSING)
        if old != new:
            raise ValueError(
                f"resume cannot change {key}: the run has {_show(old)}, got {_show(new)} "
                f"(a resume may change only {', '.join(RESUMABLE_KEYS[:3])} and logger.*)"
            )


def resumed_config(
    cfg: DictConfig, overrides: Iterable[str], groups: Iterable[str] = ()
) -> DictConfig:
    """The run ``cfg.resume``'s saved config with the command line's ``overrides`` applied.

    ``cfg`` is what the command line composed (the recipe's defaults plus ``overrides``);
    ``groups`` names the config groups (Hydra's choices). A ``key=value`` override takes its
    value from ``cfg``; a config-group override cannot be replayed on the saved config, so it is
    accepted only when it changes nothing a resume may not. What the result changes is checked
    by :func:`check_resumable` when :func:`~torchrl_srl.training.loop.train` starts.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    saved = saved_config(cfg.resume)
    merged = saved.copy()
    groups = set(groups)
    for override in OverridesParser.create().parse_overrides(list(overrides)):
        key = override.key_or_group
        if override.is_delete():
            raise ValueError(f"resume cannot delete {key}: a resumed run keeps its settings")
        if key in groups:
            check_resumable(saved, cfg)
            continue
        OmegaConf.update(merged, key, OmegaConf.select(cfg, key), force_add=True)
    return merged


def check_records(run_dir: str | os.PathLike) -> None:
    """``ValueError`` naming the file and line of a damaged record of the run."""
    for name in RECORD_FILES:
        path = Path(run_dir) / name
        if path.exists():
            read_records(path)


def trim_records(run_dir: str | os.PathLike, step: int) -> None:
    """Drop the records written after env step ``step`` (and a half-written last line); a
    damaged record elsewhere raises ``ValueError`` naming its file and line."""
    for name in RECORD_FILES:
        path = Path(run_dir) / name
        if not path.exists():
            continue
        kept = [
            line + "\n" for line, record in numbered_records(path) if record["env_steps"] <= step
        ]
        atomic_write_text(path, "".join(kept))


class ResumableTensorboardLogger(TensorboardLogger):
    """TorchRL's TensorBoard logger that hides the events at ``purge_step`` and later.

    TensorBoard drops the events an earlier process of the run logged at steps >= ``purge_step``,
    which a resumed run logs again.
    """

    def __init__(self, log_dir: str | os.PathLike, purge_step: int | None = None) -> None:
        self._purge_step = purge_step
        super().__init__(exp_name="", log_dir=str(log_dir))

    def _create_experiment(self) -> SummaryWriter:
        return SummaryWriter(log_dir=self.log_dir, purge_step=self._purge_step)


def _resumable(key: str) -> bool:
    return key in RESUMABLE_KEYS or key.startswith(RESUMABLE_PREFIXES)


def _leaves(cfg: DictConfig) -> dict[str, Any]:
    """Every leaf of ``cfg`` by dotted key; lists are leaves."""
    flat: dict[str, Any] = {}

    def walk(node: Any, prefix: str) -> None:
        if isinstance(node, Mapping) and node:
            for name, value in node.items():
                walk(value, f"{prefix}{name}.")
        else:
            flat[prefix.removesuffix(".")] = node

    walk(OmegaConf.to_container(cfg, resolve=True), "")
    return flat


def _show(value: Any) -> str:
    return "no such key" if value is _MISSING else repr(value)
