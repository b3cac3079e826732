"""``results/README.md`` and README's result blocks, generated from the committed reports.

    python -m torchrl_srl.experiments.results_doc     # writes both

The campaigns are listed in ``results/campaigns.yaml`` (a report folder and a title each). For
each, ``results/README.md`` has what was run (from the folder's manifest and summary), the
figure, the final normalised performance, the paper's claims with their verdicts and Table I,
all from the report's ``summary.json``; with ``earlier`` (reports of its first seeds, made
while later seeds ran), a table of how each claim's checks moved as seeds were added. A
campaign with a ``readme`` name also has its IQM table and one line per claim in README.md,
between ``<!-- results:<name> -->`` and ``<!-- /results:<name> -->``, rewritten in place. No
number in either is typed by hand, and a test checks both against the reports. What a reader
should make of the numbers stays in prose around the blocks.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Sequence
from pathlib import Path

from omegaconf import OmegaConf

from torchrl_srl.errors import input_errors
from torchrl_srl.experiments.manifest import read_manifest
from torchrl_srl.experiments.report import (
    STALLED_REWARD,
    claim_lines,
    claims_head,
    interval_text,
)
from torchrl_srl.experiments.table1 import table1_markdown

REPO = Path(__file__).resolve().parents[2]
INDEX = REPO / "results" / "campaigns.yaml"
DOCUMENT = REPO / "results" / "README.md"
README = REPO / "README.md"


def _grid_folder(report: Path) -> Path:
    """The results folder a report belongs to (a selection report lies in a sub-folder)."""
    return report if (report / "experiment.yaml").exists() else report.parent


def campaign_section(
    report: Path, title: str, document_dir: Path, earlier: Sequence[Path] = ()
) -> list[str]:
    """The lines of one campaign: setting, figure, final scores, claims (and how they moved
    from the ``earlier`` reports' seeds to this one's), Table I."""
    summary = json.loads((report / "summary.json").read_text())
    manifest = read_manifest(_grid_folder(report))
    sensors = manifest.get("modalities") or ["pixels", "track", "car"]
    link = os.path.relpath(report, document_dir)
    setting = (
        f"`{summary['experiment']}` on the {manifest.get('track_set', 'procedural')} track set "
        f"with {' + '.join(sensors)}, `budget={summary['budget']}` ({summary['total_steps']} "
        f"env steps a run): {summary['runs']} runs, {summary['seeds']} seed(s) x "
        f"{len(summary['tracks'])} train tracks, each tested on the other three. Report: "
        f"[{link}/table1.md]({link}/table1.md)."
    )
    table = manifest.get("coefs_table")
    if table is not None:
        setting += f" c_i table: `{table.name}` (sha256 `{table.sha256}`)."
    lines = [
        f"## {title}",
        "",
        setting,
        "",
        f"![{summary['experiment']}: normalised train and test performance, mean ± half a std]"
        f"({link}/{summary['figure']}.png)",
        "",
        "Final normalised performance (0: the track's mean first-episode reward, 1: its best "
        "episode): IQM with its stratified-bootstrap 95% CI, over the train tracks' runs and "
        "over the (run, test track) pairs.",
        "",
        *iqm_table(summary),
    ]
    if summary.get("claims"):
        lines += [
            "",
            f"{claims_head(summary)}, each check P(improvement) with its 95% CI: holds (CI "
            "above 0.5), reversed (below), not resolved (it contains 0.5):",
            "",
        ]
        for claim in summary["claims"]:
            lines += claim_lines(claim)
        if earlier:
            lines += ["", *claims_by_seeds([*earlier, report])]
    lines += [
        "",
        "Table I, the best variant per (train, evaluation) track, the diagonal training "
        "performance (`>`: the winner's 95% CI does not overlap the runner-up's, `≈`: it does):",
        "",
        table1_markdown(summary["table1"], summary["tracks"]),
        "",
    ]
    return lines


def iqm_table(summary: dict) -> list[str]:
    """The final IQMs of every variant, train and test, and the stalled test pairs."""
    lines = [
        f"| variant | train IQM [95% CI] | test IQM [95% CI] | test pairs under "
        f"{STALLED_REWARD} reward/step |",
        "|---|---|---|---|",
    ]
    for variant in summary["variants"]:
        final = summary["final"][variant]
        stalled = final["test"]["stalled"]
        lines.append(
            f"| `{variant}` | {_iqm(final['train'])} | {_iqm(final['test'])} | "
            f"{stalled['pairs']} of {stalled['of']} |"
        )
    return lines


def claims_by_seeds(reports: Sequence[Path]) -> list[str]:
    """A table of every claim check's P(improvement) [95% CI] and verdict in each report (the
    same grid at more and more seeds), a column per report."""
    summaries = [json.loads((report / "summary.json").read_text()) for report in reports]
    heads = [_seeds_head(summary["seeds"]) for summary in summaries]
    lines = [
        "How each check moved as seeds were added (P [95% CI], verdict):",
        "",
        f"| claim: check | {' | '.join(heads)} |",
        "|---|" + "---|" * len(heads),
    ]
    checks = {}  # (claim, check) -> {column: check entry}
    for column, summary in enumerate(summaries):
        for claim in summary.get("claims", []):
            for check in claim["checks"]:
                checks.setdefault((claim["claim"], check["check"]), {})[column] = check
    for (claim, check), by_column in checks.items():
        cells = [
            _check_cell(by_column[column]) if column in by_column else "-"
            for column in range(len(summaries))
        ]
        lines.append(f"| {claim}: `{check}` | {' | '.join(cells)} |")
    return lines


def _seeds_head(seeds: int) -> str:
    """``seed 0`` for a one-seed report, ``seeds 0-4`` for five."""
    return "seed 0" if seeds == 1 else f"seeds 0-{seeds - 1}"


def _check_cell(check: dict) -> str:
    return f"{check['probability']:.2f} {interval_text(*check['ci'], 2)} {check['verdict']}"


def readme_block(report: Path) -> list[str]:
    """README's lines for a campaign: its IQM table and one line per claim with its verdict."""
    summary = json.loads((report / "summary.json").read_text())
    lines = iqm_table(summary)
    if summary.get("claims"):
        lines += ["", f"{claims_head(summary)}, as the report judges them:", ""]
        lines += [claim_lines(claim)[0] for claim in summary["claims"]]
    return lines


def with_readme_blocks(text: str, index: Path = INDEX) -> str:
    """``text`` (README.md) with every campaign's block rewritten from its report."""
    for campaign in OmegaConf.load(index).campaigns:
        name = campaign.get("readme")
        if name is None:
            continue
        start, end = f"<!-- results:{name} -->", f"<!-- /results:{name} -->"
        if start not in text or end not in text:
            raise ValueError(f"README.md has no block {start} ... {end} for {campaign.report}")
        before, rest = text.split(start, 1)
        _, after = rest.split(end, 1)
        block = readme_block((index.parent / campaign.report).resolve())
        text = before + start + "\n" + "\n".join(block) + "\n" + end + after
    return text


def _iqm(entry: dict) -> str:
    low, high = entry["iqm_ci"]
    interval = "(no CI)" if low is None else f"[{low:.2f}, {high:.2f}]"
    return f"{entry['iqm']:.2f} {interval}"


def results_markdown(index: Path = INDEX, document: Path = DOCUMENT) -> str:
    """The whole document for the campaigns ``index`` lists, links relative to ``document``."""
    campaigns = OmegaConf.load(index).campaigns
    lines = [
        "# Results",
        "",
        "Generated by `python -m torchrl_srl.experiments.results_doc` from the committed "
        "reports listed in `campaigns.yaml`; do not edit by hand. What the numbers mean: "
        "[README, Results](../README.md#results).",
        "",
    ]
    for campaign in campaigns:
        report = (index.parent / campaign.report).resolve()
        earlier = [(index.parent / path).resolve() for path in campaign.get("earlier", [])]
        lines += campaign_section(report, campaign.title, document.parent.resolve(), earlier)
    return "\n".join(lines).rstrip("\n") + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--index", type=Path, default=INDEX)
    parser.add_argument("--out", type=Path, default=DOCUMENT)
    parser.add_argument("--readme", type=Path, default=README)
    args = parser.parse_args(argv)
    with input_errors():
        text = results_markdown(args.index, args.out)
        readme = with_readme_blocks(args.readme.read_text(), args.index)
    args.out.write_text(text)
    args.readme.write_text(readme)
    print(f"wrote {args.out} and the result blocks of {args.readme}")


if __name__ == "__main__":
    main()
