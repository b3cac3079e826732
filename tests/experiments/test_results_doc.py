"""results/README.md and README's result blocks are what the generator makes of the committed
reports: no number in them was typed by hand, and none went stale when a report changed."""

import json

import pytest

from torchrl_srl.experiments.results_doc import (
    DOCUMENT,
    INDEX,
    README,
    claims_by_seeds,
    results_markdown,
    with_readme_blocks,
)

STALE = "stale: run python -m torchrl_srl.experiments.results_doc"


def test_the_committed_results_document_is_what_the_reports_generate():
    assert DOCUMENT.read_text() == results_markdown(INDEX, DOCUMENT), f"results/README.md {STALE}"


def test_readmes_result_blocks_are_what_the_reports_generate():
    text = README.read_text()
    assert text == with_readme_blocks(text, INDEX), f"README.md's result blocks are {STALE}"
    assert "<!-- results:fig3-torcs-40k -->\n| variant | train IQM" in text


def _copy_campaign(tmp_path, change):
    report = tmp_path / "fig3"
    committed = INDEX.parent / "fig3-torcs-40k" / "seeds-2"
    report.mkdir()
    (report / "experiment.yaml").write_text((committed.parent / "experiment.yaml").read_text())
    summary = json.loads((committed / "summary.json").read_text())
    change(summary)
    (report / "summary.json").write_text(json.dumps(summary))
    index = tmp_path / "campaigns.yaml"
    index.write_text(f"campaigns:\n  - report: {report}\n    title: a copy\n    readme: copy\n")
    return index


def test_a_changed_report_changes_the_document_and_the_block(tmp_path):
    def change(summary):
        summary["final"]["rl"]["test"]["iqm"] = 0.123456

    index = _copy_campaign(tmp_path, change)
    text = results_markdown(index, tmp_path / "README.md")
    assert "| `rl` |" in text and "0.12 [" in text
    block = with_readme_blocks(
        "a\n<!-- results:copy -->\nSTALE-LINE\n<!-- /results:copy -->\nb\n", index
    )
    assert "STALE-LINE" not in block and "0.12 [" in block and block.endswith("-->\nb\n")
    assert "- **alt without Q-fix generalises best**:" in block  # one line per claim


def test_our_claims_are_not_headed_as_the_papers_in_the_document_and_the_block(tmp_path):
    index = _copy_campaign(tmp_path, lambda summary: summary.update(claims_by="ours"))
    text = results_markdown(index, tmp_path / "README.md")
    block = with_readme_blocks("<!-- results:copy -->\n<!-- /results:copy -->\n", index)
    for generated in (text, block):
        assert "Our claims (not the paper's)" in generated and "paper's claims" not in generated


def test_a_readme_without_the_block_is_named(tmp_path):
    index = _copy_campaign(tmp_path, lambda summary: None)
    with pytest.raises(ValueError, match=r"README\.md has no block <!-- results:copy -->"):
        with_readme_blocks("no blocks here\n", index)


def test_claims_by_seeds_puts_each_check_of_each_report_in_its_column(tmp_path):
    def report(name, seeds, probability, verdict):
        folder = tmp_path / name
        folder.mkdir()
        check = {"check": "alt > rl on test", "probability": probability, "verdict": verdict}
        claim = {"claim": "SRL helps", "verdict": verdict, "checks": [check | {"ci": [0.6, 0.9]}]}
        later = {
            "check": "sim > rl on test",
            "probability": 0.4,
            "ci": [None, None],
            "verdict": "n.r.",
        }
        claims = [claim] if seeds == 2 else [claim | {"checks": [*claim["checks"], later]}]
        (folder / "summary.json").write_text(json.dumps({"seeds": seeds, "claims": claims}))
        return folder

    lines = claims_by_seeds([report("two", 2, 0.75, "holds"), report("five", 5, 0.55, "n.r.")])
    assert lines[2] == "| claim: check | seeds 0-1 | seeds 0-4 |"
    assert lines[4] == (
        "| SRL helps: `alt > rl on test` | 0.75 [0.60, 0.90] holds | 0.55 [0.60, 0.90] n.r. |"
    )
    # a check only the later report has: '-' where the earlier has none, and no CI named
    assert lines[5].startswith("| SRL helps: `sim > rl on test` | - | 0.40 (no CI")


def test_claims_by_seeds_names_a_one_seed_report_by_its_seed(tmp_path):
    for name, seeds in (("one", 1), ("two", 2)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps({"seeds": seeds, "claims": []}))
    lines = claims_by_seeds([tmp_path / "one", tmp_path / "two"])
    assert lines[2] == "| claim: check | seed 0 | seeds 0-1 |"
