"""Reading a results folder's small records, refusing folders that cannot be aggregated.

Only each run's ``config.yaml``, ``episodes.jsonl`` and ``eval.jsonl`` are read (no model, no
checkpoint), so a folder of records can be committed and reported anywhere. A folder is refused,
naming the runs, when runs of its manifest are missing or unfinished (no evaluation at the
run's last step), when its variants do not cover the same train tracks and seeds (a grid part
launched), when its runs ran different budgets or different c_i tables (a run made before runs
recorded their table is the table its own c_i and c_Qfix hash to), or when a run has no first
episode (the 0 of the paper's scale).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_srl.experiments.coefs import table_sha256
from torchrl_srl.experiments.manifest import read_manifest, relaunch_command
from torchrl_srl.jsonl import read_records

#: A run's ``coefs_table`` where its config names no table (runs made before runs recorded one).
UNRECORDED = "none recorded"


@dataclass(frozen=True)
class RunRecords:
    variant: str
    train_track: str
    seed: int
    name: str  # the run's directory relative to the folder: its name in messages
    total_steps: int
    eval_interval_steps: int
    test_tracks: tuple[str, ...]
    episodes: tuple[dict, ...]
    evaluations: tuple[dict, ...]
    #: "<name> <sha256>" of the run's shared c_i table, "none recorded" where its config names
    #: none, None for ``rl`` (it trains no SRL term, so no table weighs anything of it)
    coefs_table: str | None = None
    #: :func:`table_sha256` of the c_i and c_Qfix the run trained with (None where they are not
    #: numbers): a run that records no table is the table whose hash its values have
    coefs_values: str | None = None


def load_results(
    folder: Path, seeds: int | None = None, variants: list[str] | None = None
) -> tuple[DictConfig, list[RunRecords]]:
    """The folder's manifest and the records of every run it lists, validated; with ``seeds``,
    only the runs of its first ``seeds`` seeds (a first full grid while later seeds run); with
    ``variants``, only those variants' runs (two variants whose grid is complete while the
    others' is not)."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    entries = manifest.runs
    if seeds is not None:
        if seeds < 1:
            raise ValueError(f"seeds={seeds}: expected a count of seeds >= 1 (1 reports seed 0)")
        entries = [entry for entry in entries if entry.seed < seeds]
    if variants is not None:
        unknown = [v for v in variants if v not in manifest.variants]
        if unknown or not variants:
            raise ValueError(
                f"variants={list(variants)}: expected one or more of this folder's variants "
                f"{list(manifest.variants)}"
            )
        entries = [entry for entry in entries if entry.variant in variants]
    runs, missing = [], []
    for entry in entries:
        run = _load_run(folder, entry)
        if run is None:
            missing.append(entry.dir)
        else:
            runs.append(run)
    if missing:
        raise ValueError(
            f"{folder}: {len(missing)} of {len(entries)} runs are missing or unfinished "
            f"(no evaluation at their last step): {missing}; launch "
            f"{relaunch_command(manifest)} to finish them"
        )
    _refuse_uneven_grid(folder, manifest, runs)
    budgets: dict[tuple[int, int], list[str]] = {}
    for run in runs:
        budgets.setdefault((run.total_steps, run.eval_interval_steps), []).append(run.name)
    if len(budgets) > 1:
        described = {
            f"total_steps={steps}, eval.interval_steps={interval}": names
            for (steps, interval), names in sorted(budgets.items())
        }
        raise ValueError(f"{folder} mixes budgets; runs per budget: {described}")
    tables: dict[str, list[str]] = {}
    for run in runs:
        if run.coefs_table is not None:
            tables.setdefault(_table_of(run, runs), []).append(run.name)
    if len(tables) > 1:
        raise ValueError(
            f"{folder} mixes c_i tables; runs per table: {dict(sorted(tables.items()))}"
        )
    without_first = [r.name for r in runs if not any(e["episode"] == 0 for e in r.episodes)]
    if without_first:
        raise ValueError(
            f"runs without their first episode (episode 0, the 0 of the normalised scale): "
            f"{without_first}"
        )
    return manifest, runs


def _refuse_uneven_grid(folder: Path, manifest: DictConfig, runs: list[RunRecords]) -> None:
    """Refuse a grid whose variants ran different (train track, seed) cells: the report compares
    variants run for run, so each needs every cell that any variant has."""
    cells = {(run.train_track, run.seed) for run in runs}
    have: dict[str, set] = {}
    for run in runs:
        have.setdefault(run.variant, set()).add((run.train_track, run.seed))
    lacking = {
        variant: [f"{variant}/{track}/seed{seed}" for track, seed in sorted(cells - own)]
        for variant, own in have.items()
        if cells - own
    }
    if lacking:
        seeds = max(int(manifest.seeds), 1 + max(seed for _, seed in cells))
        command = relaunch_command(OmegaConf.merge(manifest, {"seeds": seeds}))
        raise ValueError(
            f"{folder}: its variants ran different train tracks or seeds, and the report compares "
            f"them on the same runs; missing: {lacking}; launch {command} to run them"
        )


def _load_run(folder: Path, entry: DictConfig) -> RunRecords | None:
    run_dir = folder / entry.dir
    paths = [run_dir / name for name in ("config.yaml", "episodes.jsonl", "eval.jsonl")]
    if not all(path.exists() for path in paths):
        return None
    config = OmegaConf.load(paths[0])
    evaluations = tuple(read_records(paths[2]))
    if not any(e["env_steps"] >= config.total_steps for e in evaluations):
        return None
    return RunRecords(
        variant=entry.variant,
        train_track=entry.train_track,
        seed=entry.seed,
        name=entry.dir,
        total_steps=config.total_steps,
        eval_interval_steps=config.eval.interval_steps,
        test_tracks=tuple(config.env.test_tracks),
        episodes=tuple(read_records(paths[1])),
        evaluations=evaluations,
        coefs_table=_coefs_table(config),
        coefs_values=_coefs_values(config),
    )


def _coefs_table(config: DictConfig) -> str | None:
    if config.get("method") == "rl":
        return None
    table = config.get("srl", {}).get("coefs_table")
    return UNRECORDED if table is None else f"{table.name} {table.sha256}"


def _coefs_values(config: DictConfig) -> str | None:
    srl = config.get("srl", {})
    coefs, qfix = srl.get("coefs"), srl.get("qfix_coef")
    if config.get("method") == "rl" or not isinstance(coefs, DictConfig):
        return None
    if not isinstance(qfix, (int, float)):
        return None
    return table_sha256(srl)


def _table_of(run: RunRecords, runs: list[RunRecords]) -> str:
    """The run's c_i table: the one it records; for a run made before runs recorded their table,
    the table another run records whose hash this run's own values have (else "none recorded")."""
    if run.coefs_table != UNRECORDED:
        return run.coefs_table
    recorded = {r.coefs_table for r in runs} - {None, UNRECORDED}
    matching = [table for table in recorded if table.rsplit(" ", 1)[-1] == run.coefs_values]
    return matching[0] if matching else UNRECORDED
