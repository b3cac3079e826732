"""Every committed report under results/ is what the report command makes of the committed
records: nobody edited a table by hand, and no record changed without its report."""

import json
import shutil
from pathlib import Path

import pytest

from torchrl_srl.experiments.report import write_report

RESULTS = Path(__file__).resolve().parents[2] / "results"
REPORTED = sorted(p.parent for p in RESULTS.glob("*/table1.md"))
# The report of a selection of a grid (``report <folder> --seeds N --variants A B``), made while
# later runs go on, in the sub-folder that names it (``seeds-1``, ``variants-rl-sim``,
# ``seeds-2-variants-rl-sim``).
SELECTIONS = sorted(p.parent for p in RESULTS.glob("*/*/table1.md"))
SELECTION_NAMES = sorted({p.name for p in SELECTIONS})


def _copy_beside_the_others(folder: Path, tmp_path: Path) -> Path:
    """A copy of ``folder`` to report in, its sibling results folders linked beside it: a grid's
    manifest may name runs in another experiment's folder (fig5's ``alt`` and ``rl`` are fig3's,
    ``../fig3-torcs-40k/alt/...``)."""
    copy = tmp_path / folder.name
    shutil.copytree(
        folder, copy, ignore=shutil.ignore_patterns("table1.md", "summary.json", *SELECTION_NAMES)
    )
    for sibling in RESULTS.iterdir():
        if sibling.is_dir() and sibling.name != folder.name:
            (tmp_path / sibling.name).symlink_to(sibling, target_is_directory=True)
    return copy


def test_there_is_a_committed_report():
    assert REPORTED or SELECTIONS, f"no results/<folder>[/<selection>]/table1.md under {RESULTS}"


@pytest.mark.parametrize("folder", REPORTED, ids=[p.name for p in REPORTED])
def test_a_committed_report_is_what_the_report_command_regenerates(folder, tmp_path):
    copy = _copy_beside_the_others(folder, tmp_path)
    write_report(copy)
    for name in ("table1.md", "summary.json"):
        assert (copy / name).read_text() == (folder / name).read_text(), name


@pytest.mark.parametrize(
    "report", SELECTIONS, ids=[f"{p.parent.name}/{p.name}" for p in SELECTIONS]
)
def test_a_committed_selection_report_is_what_the_report_command_regenerates(report, tmp_path):
    copy = _copy_beside_the_others(report.parent, tmp_path)
    reported = json.loads((report / "summary.json").read_text())
    seeds = reported["seeds"] if report.name.startswith("seeds-") else None
    out = write_report(copy, seeds, reported["variants"])["table"].parent
    assert out.name == report.name
    for name in ("table1.md", "summary.json"):
        assert (out / name).read_text() == (report / name).read_text(), name
