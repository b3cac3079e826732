"""The figure of a report: training and test curves per variant, mean ± half a std (Figs. 3-6)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: a report runs on machines without a display
import matplotlib.pyplot as plt


def plot_curves(curves: Mapping[str, Mapping], path: Path, title: str) -> None:
    """``curves[variant][kind]`` with ``steps``, ``mean``, ``half_std``; kind train or test."""
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for axis, kind in zip(axes, ("train", "test"), strict=True):
        for variant, by_kind in curves.items():
            curve = by_kind[kind]
            steps = curve["steps"]
            low = [m - h for m, h in zip(curve["mean"], curve["half_std"], strict=True)]
            high = [m + h for m, h in zip(curve["mean"], curve["half_std"], strict=True)]
            (line,) = axis.plot(steps, curve["mean"], label=variant)
            axis.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
        axis.set_title(f"{kind} performance")
        axis.set_xlabel("env steps")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("normalised performance")
    axes[1].legend(fontsize="small")
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
