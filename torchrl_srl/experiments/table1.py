"""Table I (§V): the best variant for each (train track, evaluation track) pair.

The diagonal (evaluated on the train track) is the final training performance; the other cells
the final test performance on that track. Each cell names the best variant by mean score over
its runs, the runner-up, and whether their bootstrap 95% confidence intervals of the mean
overlap (if they do, the data do not separate the two; with one run a cell there is no
interval, and the overlap is ``None``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from torchrl_srl.experiments.statistics import mean_with_ci


def best_per_pair(
    pair_scores: Mapping[tuple[str, str], Mapping[str, list[float]]],
) -> list[dict]:
    """``pair_scores[(train, eval)][variant]``: one score per run. One row per pair."""
    rows = []
    for (train, evaluated), by_variant in sorted(pair_scores.items()):
        ranked = sorted(
            (
                (*mean_with_ci(np.asarray(scores, dtype=float)[:, None]), variant)
                for variant, scores in by_variant.items()
            ),
            key=lambda item: (-item[0], item[3]),
        )
        best, runner_up = ranked[0], ranked[1] if len(ranked) > 1 else None
        rows.append(
            {
                "train_track": train,
                "eval_track": evaluated,
                "best": best[3],
                "best_mean": best[0],
                "best_ci": [best[1], best[2]],
                "runner_up": runner_up[3] if runner_up else None,
                "runner_up_mean": runner_up[0] if runner_up else None,
                "runner_up_ci": [runner_up[1], runner_up[2]] if runner_up else None,
                "intervals_overlap": (
                    None
                    if runner_up is None or min(map(len, by_variant.values())) < 2
                    else bool(best[1] <= runner_up[2])
                ),
            }
        )
    return rows


def table1_markdown(rows: list[dict], tracks: list[str]) -> str:
    cells = {(r["train_track"], r["eval_track"]): r for r in rows}
    lines = [
        "| train \\ eval | " + " | ".join(tracks) + " |",
        "|---|" + "---|" * len(tracks),
    ]
    for train in tracks:
        row = [f"**{train}**"]
        for evaluated in tracks:
            cell = cells[(train, evaluated)]
            text = f"**{cell['best']}** {cell['best_mean']:.2f}"
            if cell["runner_up"]:
                relation = {True: "≈", False: ">", None: "vs"}[cell["intervals_overlap"]]
                text += f" {relation} {cell['runner_up']} {cell['runner_up_mean']:.2f}"
            row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
