"""docs/results.md is what its generator makes of the committed reports: no number in it was
typed by hand, and none went stale when a report changed."""

import json

from torchrl_srl.experiments.results_doc import DOCUMENT, INDEX, results_markdown


def test_the_committed_results_document_is_what_the_reports_generate():
    assert DOCUMENT.read_text() == results_markdown(INDEX, DOCUMENT), (
        "docs/results.md is stale: run python -m torchrl_srl.experiments.results_doc"
    )


def test_a_changed_report_changes_the_document(tmp_path):
    # A copy of one campaign whose summary says otherwise must not give the committed text.
    report = tmp_path / "fig3"
    committed = INDEX.parent / "../results/fig3-torcs-40k"
    report.mkdir()
    (report / "experiment.yaml").write_text((committed / "experiment.yaml").read_text())
    summary = json.loads((committed / "summary.json").read_text())
    summary["final"]["rl"]["test"]["iqm"] = 0.123456
    (report / "summary.json").write_text(json.dumps(summary))
    index = tmp_path / "results.yaml"
    index.write_text(f"campaigns:\n  - report: {report}\n    title: a copy\n")
    text = results_markdown(index, tmp_path / "results.md")
    assert "| `rl` |" in text and "0.12 [" in text
