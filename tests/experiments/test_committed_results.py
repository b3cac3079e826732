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


def test_there_is_a_committed_report():
    assert REPORTED or SELECTIONS, f"no results/<folder>[/<selection>]/table1.md under {RESULTS}"


@pytest.mark.parametrize("folder", REPORTED, ids=[p.name for p in REPORTED])
def test_a_committed_report_is_what_the_report_command_regenerates(folder, tmp_path):
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns("table1.md", "summary.json"))
    write_report(copy)
    for name in ("table1.md", "summary.json"):
        assert (copy / name).read_text() == (folder / name).read_text(), name


@pytest.mark.parametrize(
    "report", SELECTIONS, ids=[f"{p.parent.name}/{p.name}" for p in SELECTIONS]
)
def test_a_committed_selection_report_is_what_the_report_command_regenerates(report, tmp_path):
    folder = report.parent
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns(*(p.name for p in SELECTIONS)))
    reported = json.loads((report / "summary.json").read_text())
    seeds = reported["seeds"] if report.name.startswith("seeds-") else None
    out = write_report(copy, seeds, reported["variants"])["table"].parent
    assert out.name == report.name
    for name in ("table1.md", "summary.json"):
        assert (out / name).read_text() == (report / name).read_text(), name
