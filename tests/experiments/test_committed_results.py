"""Every committed report under results/ is what the report command makes of the committed
records: nobody edited a table by hand, and no record changed without its report."""

import shutil
from pathlib import Path

import pytest

from torchrl_srl.experiments.report import write_report

RESULTS = Path(__file__).resolve().parents[2] / "results"
REPORTED = sorted(p.parent for p in RESULTS.glob("*/table1.md"))
# The report of a grid's first N seeds (``report <folder> --seeds N``), made while later seeds run.
FIRST_SEEDS = sorted(p.parent for p in RESULTS.glob("*/seeds-*/table1.md"))


def test_there_is_a_committed_report():
    assert REPORTED, f"no results/<folder>/table1.md under {RESULTS}"


@pytest.mark.parametrize("folder", REPORTED, ids=[p.name for p in REPORTED])
def test_a_committed_report_is_what_the_report_command_regenerates(folder, tmp_path):
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns("table1.md", "summary.json"))
    write_report(copy)
    for name in ("table1.md", "summary.json"):
        assert (copy / name).read_text() == (folder / name).read_text(), name


@pytest.mark.parametrize(
    "report", FIRST_SEEDS, ids=[f"{p.parent.name}/{p.name}" for p in FIRST_SEEDS]
)
def test_a_committed_first_seeds_report_is_what_the_report_command_regenerates(report, tmp_path):
    folder = report.parent
    copy = tmp_path / folder.name
    shutil.copytree(folder, copy, ignore=shutil.ignore_patterns("seeds-*"))
    out = write_report(copy, int(report.name.removeprefix("seeds-")))["table"].parent
    for name in ("table1.md", "summary.json"):
        assert (out / name).read_text() == (report / name).read_text(), name
