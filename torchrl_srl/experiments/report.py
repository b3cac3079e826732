"""The figures, Table I and summary of a finished grid.

    python -m torchrl_srl.experiments.report results/fig3-short

writes into that folder ``table1.md`` (findings, Table I, final scores, diagnostics),
``<figure>.png`` (training and test curves, e.g. ``fig3.png``) and ``summary.json`` (every
number of both). Only the runs' small records are read (:mod:`.records`). Performance is the
paper's normalised scale (§IV, :mod:`.curves`); each variant's final scores are given as the
paper's mean ± half a std and as rliable's IQM with stratified-bootstrap 95% CIs; the finding
lines compare the experiment's ``compare`` pairs, and its ``claims`` (the paper's statements,
e.g. "alt > rl on test") each get a verdict from P(improvement) and its CI: ``holds`` (CI above
0.5), ``reversed`` (below) or ``not resolved`` (the CI contains 0.5). The same records give byte-identical
``table1.md`` and ``summary.json``. ``--seeds N`` and ``--variants A B`` report a part of the
grid (its first seeds, some variants) into a sub-folder naming it, while the rest runs.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from torchrl_srl.experiments.curves import folder_scales, run_curves
from torchrl_srl.experiments.figures import plot_curves
from torchrl_srl.experiments.manifest import read_manifest
from torchrl_srl.experiments.records import RunRecords, load_results
from torchrl_srl.experiments.statistics import (
    iqm_with_ci,
    mean_half_std,
    probability_of_improvement,
)
from torchrl_srl.experiments.table1 import best_per_pair, table1_markdown

# Reward per step (eq. 12) under which a run's best parameters have not learnt to drive an
# unseen track at its last evaluation: the car stands, creeps or leaves the road.
STALLED_REWARD = 0.5


def build_summary(
    folder: Path, seeds: int | None = None, variants: list[str] | None = None
) -> dict:
    """Everything the report shows, as plain data (of the first ``seeds`` seeds and of
    ``variants`` if given). The normalised scale is that of the runs reported."""
    manifest, runs = load_results(folder, seeds, variants)
    scales = folder_scales(runs)
    curves = {id(run): run_curves(run, scales) for run in runs}
    reported = [v for v in manifest.variants if variants is None or v in variants]
    tracks = sorted({run.train_track for run in runs})
    by_variant: dict[str, list[RunRecords]] = {v: [] for v in reported}
    for run in runs:
        by_variant[run.variant].append(run)

    summary_curves, final, matrices = {}, {}, {}
    pair_scores: dict[tuple[str, str], dict[str, list[float]]] = defaultdict(dict)
    for variant, members in by_variant.items():
        members.sort(key=lambda r: (r.train_track, r.seed))
        steps = curves[id(members[0])].steps
        train = np.array([curves[id(r)].train for r in members])
        # One test sample per (run, test track): 24 per variant in the paper's grid.
        test = np.array([t for r in members for t in curves[id(r)].test.values()])
        summary_curves[variant] = {
            "train": _curve(steps, train),
            "test": _curve(steps, test),
        }
        # rliable's tasks: train tracks (runs = seeds) and (train, test) pairs.
        train_matrix = _by_task(members, lambda r: {r.train_track: curves[id(r)].train[-1]})
        test_matrix = _by_task(
            members,
            lambda r: {f"{r.train_track}->{t}": v[-1] for t, v in curves[id(r)].test.items()},
        )
        # Learning speed: the mean of the train curve over the evaluations (its area).
        speed_matrix = _by_task(
            members, lambda r: {r.train_track: float(np.mean(curves[id(r)].train))}
        )
        matrices[variant] = {"train": train_matrix, "test": test_matrix, "speed": speed_matrix}
        final[variant] = {
            kind: _final_scores(matrices[variant][kind]) for kind in ("train", "test")
        }
        final[variant]["test"]["stalled"] = _stalled(members)
        for run in members:
            pair_scores[(run.train_track, run.train_track)].setdefault(variant, []).append(
                curves[id(run)].train[-1]
            )
            for track, values in curves[id(run)].test.items():
                pair_scores[(run.train_track, track)].setdefault(variant, []).append(values[-1])

    table = best_per_pair(pair_scores)
    claims = [_claim(entry, matrices) for entry in claims_of(manifest)]
    comparisons = [
        _compare(a, b, matrices, table)
        for a, b in manifest.compare
        if a in matrices and b in matrices
    ]
    return _finite(
        {
            "experiment": manifest.experiment,
            "figure": manifest.figure,
            "budget": manifest.budget,
            # The seeds reported, not the manifest's count (the last launch's value).
            "seeds": len({run.seed for run in runs}),
            "runs": len(runs),
            "total_steps": runs[0].total_steps,
            "variants": reported,
            "tracks": tracks,
            "scales": {t: {"zero": s.zero, "one": s.one} for t, s in sorted(scales.items())},
            "curves": summary_curves,
            "final": final,
            "table1": table,
            "comparisons": comparisons,
            "findings": [c["finding"] for c in comparisons] + _table_findings(table),
            **({"claims": claims} if claims else {}),
            # Only where they are not the paper's: the summaries of its experiments stay as made.
            **({"claims_by": by} if claims and (by := claims_by(manifest)) != "paper" else {}),
            "diagnostics": _diagnostics(by_variant),
        }
    )


def _curve(steps, values: np.ndarray) -> dict:
    return {
        "steps": list(steps),
        "mean": values.mean(axis=0).tolist(),
        "half_std": (values.std(axis=0) / 2).tolist(),
    }


def _by_task(members: list[RunRecords], scores_of) -> np.ndarray:
    """A (runs x tasks) matrix: runs of a task are its seeds, tasks in sorted order."""
    per_task: dict[str, list[float]] = defaultdict(list)
    for run in sorted(members, key=lambda r: r.seed):
        for task, value in scores_of(run).items():
            per_task[task].append(value)
    return np.array([per_task[task] for task in sorted(per_task)]).T


def _final_scores(matrix: np.ndarray) -> dict:
    mean, half_std = mean_half_std(matrix)
    iqm, low, high = iqm_with_ci(matrix)
    return {"mean": mean, "half_std": half_std, "iqm": iqm, "iqm_ci": [low, high]}


def _last_evaluation(run: RunRecords) -> list[dict]:
    """The records of a run's last evaluation, one per evaluated track."""
    last = max(e["env_steps"] for e in run.evaluations)
    return [e for e in run.evaluations if e["env_steps"] == last]


def _stalled(members: list[RunRecords]) -> dict:
    """How many (run, test track) pairs end under ``STALLED_REWARD``, of how many."""
    last_rewards = [
        e["mean_reward"]
        for run in members
        for e in _last_evaluation(run)
        if e["track"] in run.test_tracks
    ]
    stalled = sum(reward < STALLED_REWARD for reward in last_rewards)
    return {"below_reward": STALLED_REWARD, "pairs": stalled, "of": len(last_rewards)}


def _compare(a: str, b: str, matrices: dict, table: list[dict]) -> dict:
    test_a, test_b = matrices[a]["test"], matrices[b]["test"]
    train_a, train_b = matrices[a]["train"], matrices[b]["train"]
    test_wins = int((test_a.mean(axis=0) > test_b.mean(axis=0)).sum())
    train_wins = int((train_a.mean(axis=0) > train_b.mean(axis=0)).sum())
    p, low, high = probability_of_improvement(test_a, test_b)
    finding = (
        f"test performance of {a} > {b} on {test_wins} of {test_a.shape[1]} (train, test) "
        f"pairs, train performance on {train_wins} of {train_a.shape[1]} tracks; "
        f"P({a} > {b}) on test = {p:.2f} {interval_text(low, high, 2)}"
    )
    return {
        "better": a,
        "baseline": b,
        "test_pairs_won": test_wins,
        "test_pairs": int(test_a.shape[1]),
        "train_tracks_won": train_wins,
        "train_tracks": int(train_a.shape[1]),
        "probability_of_improvement_test": p,
        "probability_of_improvement_test_ci": [low, high],
        "finding": finding,
    }


#: A claim's check: "<variant> > <variant> on <test|train|speed>" (speed: the train curve's mean).
CHECK = re.compile(r"^(\w+) > (\w+) on (test|train|speed)$")
#: Where a folder whose manifest predates ``claims`` finds its experiment's.
EXPERIMENTS = Path(__file__).resolve().parents[2] / "recipes" / "config" / "experiment"
ON = {"test": "test pairs", "train": "train tracks", "speed": "training speed"}
#: Whose claims an experiment checks (``claims_by``), and how a report heads them.
CLAIMS_HEAD = {"paper": "The paper's claims (§V)", "ours": "Our claims (not the paper's)"}


def claims_of(manifest) -> list:
    """The experiment's claims: its manifest's, else its config's in this checkout, else none."""
    return list(_experiment_key(manifest, "claims", []))


def claims_by(manifest) -> str:
    """Whose claims they are: ``paper`` (§V's statements) or ``ours`` (e.g. dynamic scaling,
    which the paper leaves to future work)."""
    by = _experiment_key(manifest, "claims_by", "paper")
    if by not in CLAIMS_HEAD:
        known = list(CLAIMS_HEAD)
        raise ValueError(f"claims_by={by!r} in {manifest.experiment}: expected one of {known}")
    return by


def _experiment_key(manifest, key: str, default):
    """``key`` of the manifest, else of the experiment's config in this checkout (a manifest
    written before the key existed), else ``default``."""
    if key in manifest:
        return manifest[key]
    path = EXPERIMENTS / f"{manifest.experiment}.yaml"
    return OmegaConf.load(path).get(key, default) if path.exists() else default


def _claim(entry, matrices: dict) -> dict:
    """One claim (the paper's, or ours) with a verdict per check and overall.

    A check "a > b on <kind>" holds when the 95% CI of P(a > b) lies above 0.5, is reversed
    when it lies below, and is not resolved when it contains 0.5 (or there is no CI). A claim
    that ``expect``s its checks holds when every check does, is contradicted when any check is
    reversed, else not resolved. A claim that a change gains nothing (``expect_no_gain``, e.g.
    Fig. 4's "little to be gained from sample reuse beyond 16" as ``rl_k32 > rl on train``) is
    contradicted when any check holds, else consistent: no check shows a gain, which two seeds
    cannot prove to be none. Checks whose variants the report lacks are left out.
    """
    keys = [key for key in ("expect", "expect_no_gain") if key in entry]
    if len(keys) != 1:
        raise ValueError(f"claim {entry.claim!r}: expected one of expect or expect_no_gain")
    no_gain = keys == ["expect_no_gain"]
    checks = []
    for text in entry[keys[0]]:
        match = CHECK.match(text)
        if match is None:
            raise ValueError(
                f"claim {entry.claim!r}: check {text!r} is not '<variant> > <variant> on "
                f"<test|train|speed>'"
            )
        a, b, kind = match.groups()
        if a not in matrices or b not in matrices:
            continue
        p, low, high = probability_of_improvement(matrices[a][kind], matrices[b][kind])
        resolved = low is not None and math.isfinite(low) and math.isfinite(high)
        if resolved and low > 0.5:
            verdict = "holds"
        elif resolved and high < 0.5:
            verdict = "reversed"
        else:
            verdict = "not resolved"
        checks.append({"check": text, "probability": p, "ci": [low, high], "verdict": verdict})
    verdicts = {check["verdict"] for check in checks}
    if not checks:
        overall = "not tested (its variants are not in this report)"
    elif no_gain:
        overall = "contradicted" if "holds" in verdicts else "consistent (no check shows a gain)"
    elif verdicts == {"holds"}:
        overall = "holds"
    elif "reversed" in verdicts:
        overall = "contradicted"
    else:
        overall = "not resolved"
    return {"claim": entry.claim, "verdict": overall, "checks": checks}


def claim_lines(claim: dict) -> list[str]:
    counts: dict[str, int] = defaultdict(int)
    for check in claim["checks"]:
        counts[check["verdict"]] += 1
    tally = ", ".join(f"{verdict} {n}" for verdict, n in sorted(counts.items()))
    of = f" ({tally} of {len(claim['checks'])} checks)" if len(claim["checks"]) > 1 else ""
    lines = [f"- **{claim['claim']}**: {claim['verdict']}{of}"]
    for check in claim["checks"]:
        a, b, kind = CHECK.match(check["check"]).groups()
        lines.append(
            f"  - {a} > {b} on {ON[kind]}: P = {check['probability']:.2f} "
            f"{interval_text(*check['ci'], 2)}, {check['verdict']}"
        )
    return lines


def _table_findings(table: list[dict]) -> list[str]:
    """Table I's wins per variant: on the test pairs, then on the diagonal (train tracks)."""
    test = [row for row in table if row["train_track"] != row["eval_track"]]
    train = [row for row in table if row["train_track"] == row["eval_track"]]
    return [
        _wins_line("best test variant per pair", test),
        _wins_line("best train variant per track", train),
    ]


def _wins_line(what: str, rows: list[dict]) -> str:
    wins: dict[str, int] = defaultdict(int)
    for row in rows:
        wins[row["best"]] += 1
    counts = ", ".join(f"{v} {n}" for v, n in sorted(wins.items(), key=lambda i: (-i[1], i[0])))
    line = f"Table I: {what}: {counts} (of {len(rows)})"
    if any(row["intervals_overlap"] is None for row in rows):
        return line + "; one run a pair or one variant: no intervals to separate them"
    separated = sum(row["intervals_overlap"] is False for row in rows)
    return line + f"; {separated} separated from the runner-up by non-overlapping 95% CIs"


def _diagnostics(by_variant: dict[str, list[RunRecords]]) -> dict:
    """Mean ± half std over runs of each ``diagnostics`` entry at the last evaluation, per
    variant: ``test`` over (run, test track), ``train`` over runs. An evaluation record carries
    its test track's figures and, under ``train/<name>``, the train track's (the same in every
    record of one evaluation, so taken once a run)."""
    summary: dict = {}
    for variant, members in by_variant.items():
        values: dict[tuple[str, str], list[float]] = defaultdict(list)
        for run in members:
            final = [e for e in _last_evaluation(run) if e.get("diagnostics")]
            for index, record in enumerate(final):
                for name, value in record["diagnostics"].items():
                    if not name.startswith("train/"):
                        values[("test", name)].append(float(value))
                    elif index == 0:
                        values[("train", name.removeprefix("train/"))].append(float(value))
        for (kind, name), series in sorted(values.items()):
            # A diagnostic can be undefined on a run (NaN, e.g. R^2 of a constant target): the
            # statistic is over the runs where it is defined, and says how many those are.
            finite = [value for value in series if math.isfinite(value)]
            mean, half_std = mean_half_std(finite) if finite else (None, None)
            # R^2 has no lower bound: one run whose probe fails badly on a track where the
            # quantity barely varies (a car standing still) can decide the mean; the median
            # says what a typical run shows.
            summary.setdefault(variant, {}).setdefault(kind, {})[name] = {
                "mean": mean,
                "half_std": half_std,
                "median": statistics.median(finite) if finite else None,
                "n": len(finite),
                "undefined": len(series) - len(finite),
            }
    return summary


def interval_text(low, high, digits: int) -> str:
    """``[low, high]``, or why there is none (NaN in a finding, null in summary.json)."""
    if low is None or high is None or not (math.isfinite(low) and math.isfinite(high)):
        return "(no CI: one run a task)"
    return f"[{low:.{digits}f}, {high:.{digits}f}]"


def _finite(value):
    """JSON-safe: NaN and infinities become null."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    return value


def report_markdown(summary: dict) -> str:
    def score(entry: dict) -> str:
        return (
            f"{entry['mean']:.3f} ± {entry['half_std']:.3f} | "
            f"{entry['iqm']:.3f} {interval_text(*entry['iqm_ci'], 3)}"
        )

    def stalled(entry: dict) -> str:
        return f"{entry['pairs']} of {entry['of']}"

    lines = [
        f"# {summary['experiment']} ({summary['budget']} budget: {summary['total_steps']} env "
        f"steps a run, {summary['seeds']} seed(s) x {len(summary['tracks'])} train tracks, "
        f"{summary['runs']} runs)",
        "",
        "Normalised performance (§IV: 0 = mean first-episode reward on the track, 1 = best "
        "episode on it); mean ± half a std over runs, and IQM with a stratified-bootstrap 95% CI.",
        "",
        "## Findings",
        "",
        *[f"- {line}" for line in summary["findings"]],
        "",
        *_claims_section(summary),
        "## Table I: best variant per (train, evaluation) track",
        "",
        "Diagonal: training performance. Best vs runner-up: `≈` their 95% CIs overlap, `>` they "
        "do not, `vs` no intervals (one run a cell).",
        "",
        table1_markdown(summary["table1"], summary["tracks"]),
        "",
        "## Final performance",
        "",
        "| variant | train mean ± ½std | train IQM [95% CI] | test mean ± ½std | test IQM [95% CI] "
        f"| test pairs under {STALLED_REWARD} reward/step |",
        "|---|---|---|---|---|---|",
        *[
            f"| {v} | {score(summary['final'][v]['train'])} | {score(summary['final'][v]['test'])} "
            f"| {stalled(summary['final'][v]['test']['stalled'])} |"
            for v in summary["variants"]
        ],
    ]
    if summary["diagnostics"]:
        lines += [
            "",
            "## Diagnostics at the last evaluation (mean ± ½std and median over runs)",
            "",
            "| variant | tracks | diagnostic | value |",
            "|---|---|---|---|",
        ]
        for variant, kinds in summary["diagnostics"].items():
            for kind, entries in kinds.items():
                for name, entry in entries.items():
                    value = (
                        "undefined"
                        if entry["mean"] is None
                        else f"{entry['mean']:.3f} ± {entry['half_std']:.3f}, median "
                        f"{entry['median']:.3f} (n={entry['n']})"
                    )
                    lines.append(f"| {variant} | {kind} | {name} | {value} |")
    return "\n".join(lines) + "\n"


def _claims_section(summary: dict) -> list[str]:
    if not summary.get("claims"):
        return []
    lines = [
        f"## {claims_head(summary)}",
        "",
        "Each check is P(improvement) with its stratified-bootstrap 95% CI: holds (CI above "
        "0.5), reversed (below), not resolved (it contains 0.5). Training speed: the mean of a "
        "run's normalised train curve over its evaluations.",
        "",
    ]
    for claim in summary["claims"]:
        lines += claim_lines(claim)
    return [*lines, ""]


def claims_head(summary: dict) -> str:
    """``The paper's claims (§V)``, or ``Our claims (not the paper's)`` for ours."""
    return CLAIMS_HEAD[summary.get("claims_by", "paper")]


def report_folder(folder: Path, seeds: int | None, variants: list[str] | None) -> Path:
    """Where a report goes: ``folder`` itself for the whole grid, else a sub-folder naming the
    selection, e.g. ``seeds-1``, ``variants-rl-sim``, ``seeds-2-variants-rl-sim`` (a variant's
    own name is its runs' folder)."""
    parts = [f"seeds-{seeds}"] if seeds is not None else []
    parts += ["variants", *variants] if variants else []
    return folder / "-".join(parts) if parts else folder


def write_report(
    folder: Path, seeds: int | None = None, variants: list[str] | None = None
) -> dict[str, Path]:
    """Write table1.md, <figure>.png and summary.json into ``folder``, or for the report of the
    first ``seeds=N`` seeds or of some ``variants`` into a sub-folder naming them
    (:func:`report_folder`); returns their paths."""
    folder = Path(folder)
    summary = build_summary(folder, seeds, variants)
    every = summary["variants"] == list(read_manifest(folder).variants)  # the whole grid's
    out = report_folder(folder, seeds, None if every else summary["variants"])
    out.mkdir(exist_ok=True)
    paths = {
        "table": out / "table1.md",
        "figure": out / f"{summary['figure']}.png",
        "summary": out / "summary.json",
    }
    paths["table"].write_text(report_markdown(summary))
    paths["summary"].write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n")
    plot_curves(
        summary["curves"],
        paths["figure"],
        f"{summary['experiment']}: {summary['budget']} budget, {summary['runs']} runs",
    )
    return paths


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a results folder, e.g. results/fig3-short")
    parser.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="report only the first N seeds, into <folder>/seeds-N (a first grid while more run)",
    )
    parser.add_argument(
        "--variants",
        nargs="+",
        default=None,
        help="report only these variants, into <folder>/variants-A-B (with --seeds: "
        "<folder>/seeds-N-variants-A-B), e.g. two whose runs are in while others' run",
    )
    args = parser.parse_args(argv)
    try:
        paths = write_report(args.folder, args.seeds, args.variants)
    except (ValueError, FileNotFoundError) as error:
        parser.exit(2, f"report: {error}\n")
    for path in paths.values():
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
