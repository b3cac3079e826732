import json
import re
import shutil

import pytest
from omegaconf import OmegaConf

from tests.experiments.conftest import write_run
from torchrl_srl.experiments.report import build_summary, main, write_report


def test_report_writes_table_figure_and_summary_with_the_better_variant_ahead(results_folder):
    paths = write_report(results_folder)
    assert sorted(p.name for p in paths.values()) == ["fig3.png", "summary.json", "table1.md"]
    assert paths["figure"].stat().st_size > 0
    summary = json.loads(paths["summary"].read_text())
    assert summary["final"]["alt"]["test"]["mean"] > summary["final"]["rl"]["test"]["mean"]
    low, high = summary["final"]["alt"]["test"]["iqm_ci"]
    assert low <= summary["final"]["alt"]["test"]["iqm"] <= high
    assert len(summary["table1"]) == 16  # 4 x 4 pairs, diagonal included
    assert all(row["best"] == "alt" and row["runner_up"] == "rl" for row in summary["table1"])
    (comparison,) = summary["comparisons"]
    assert comparison["test_pairs_won"] == 12 and comparison["train_tracks_won"] == 4
    assert comparison["probability_of_improvement_test"] == 1.0
    table = paths["table"].read_text()
    assert "test performance of alt > rl on 12 of 12 (train, test) pairs" in table
    # Each track's scale: 0 = mean first episode over its runs, 1 = its best episode.
    assert summary["scales"]["track1"] == pytest.approx({"zero": 0.05, "one": 8.1})


def test_report_is_byte_identical_on_the_same_records(results_folder, tmp_path):
    copy = tmp_path / "copy" / results_folder.name
    shutil.copytree(results_folder, copy)
    write_report(results_folder)
    write_report(copy)
    for name in ("table1.md", "summary.json"):
        assert (results_folder / name).read_bytes() == (copy / name).read_bytes()


def test_diagnostics_are_aggregated_per_variant_and_train_or_test(results_folder):
    paths = write_report(results_folder)
    diagnostics = json.loads(paths["summary"].read_text())["diagnostics"]
    assert diagnostics["alt"]["test"]["probe_r2/track_pos"]["mean"] == pytest.approx(0.5)
    assert diagnostics["rl"]["test"]["probe_r2/track_pos"]["n"] == 8 * 3
    # The train track's figures ride in every record of an evaluation: counted once a run.
    assert diagnostics["alt"]["train"]["knn_mse"] == {
        "mean": 0.5,
        "half_std": 0.0,
        "median": 0.5,
        "n": 8,
        "undefined": 0,
    }
    assert (
        "| alt | test | probe_r2/track_pos | 0.500 ± 0.000, median 0.500 (n=24) |"
        in paths["table"].read_text()
    )


def test_an_undefined_diagnostic_is_left_out_and_counted(results_folder):
    evaluations = results_folder / "rl" / "track1" / "seed0" / "eval.jsonl"
    evaluations.write_text(
        evaluations.read_text().replace('"train/knn_mse": 1.0', '"train/knn_mse": NaN')
    )
    entry = build_summary(results_folder)["diagnostics"]["rl"]["train"]["knn_mse"]
    assert entry == {"mean": 1.0, "half_std": 0.0, "median": 1.0, "n": 7, "undefined": 1}


def test_the_median_of_a_diagnostic_is_reported_beside_its_mean(results_folder):
    # One run's probe failing badly on one track decides an unbounded R^2's mean, not its median.
    evaluations = results_folder / "rl" / "track1" / "seed0" / "eval.jsonl"
    lines = evaluations.read_text().splitlines()
    before = build_summary(results_folder)["diagnostics"]["rl"]["test"]["probe_r2/track_pos"]
    last = json.loads(lines[-1])
    last["diagnostics"]["probe_r2/track_pos"] = -1e9
    lines[-1] = json.dumps(last)
    evaluations.write_text("\n".join(lines) + "\n")
    entry = build_summary(results_folder)["diagnostics"]["rl"]["test"]["probe_r2/track_pos"]
    assert entry["median"] == before["median"] == before["mean"] and entry["mean"] < -1e7


def test_a_missing_run_is_named(results_folder):
    shutil.rmtree(results_folder / "alt" / "track3" / "seed1")
    with pytest.raises(ValueError, match=r"missing or unfinished.*alt/track3/seed1"):
        build_summary(results_folder)


def test_an_unfinished_run_is_named(results_folder):
    evaluations = results_folder / "rl" / "track2" / "seed0" / "eval.jsonl"
    evaluations.write_text("".join(evaluations.read_text().splitlines(True)[:3]))
    with pytest.raises(ValueError, match=r"rl/track2/seed0"):
        build_summary(results_folder)


def test_mixed_budgets_are_refused_naming_the_runs(results_folder):
    run = results_folder / "alt" / "track1" / "seed0"
    shutil.rmtree(run)
    write_run(run, "track1", level=2.0, seed=0, total_steps=300)
    with pytest.raises(ValueError, match=r"mixes budgets.*total_steps=300.*alt/track1/seed0"):
        build_summary(results_folder)


def test_a_run_without_its_first_episode_is_named(results_folder):
    run = results_folder / "rl" / "track4" / "seed1"
    shutil.rmtree(run)
    write_run(run, "track4", level=1.0, seed=1, first_episode=False)
    with pytest.raises(ValueError, match=r"first episode.*rl/track4/seed1"):
        build_summary(results_folder)


def test_the_command_line_names_a_folder_without_manifest(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path)])
    assert exit_info.value.code == 2
    assert "experiment.yaml" in capsys.readouterr().err


def test_runs_shared_with_another_experiment_are_read_from_its_folder(results_folder):
    # fig4's K = 16 runs live in fig3's folder: the manifest points there.
    other = results_folder.parent / "fig4-tiny"
    other.mkdir()
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    for run in manifest.runs:
        run.dir = f"../{results_folder.name}/{run.dir}"
    manifest.experiment, manifest.figure = "fig4", "fig4"
    OmegaConf.save(manifest, other / "experiment.yaml")
    paths = write_report(other)
    assert paths["figure"].name == "fig4.png"


def test_a_variant_lacking_runs_that_another_has_is_named(results_folder):
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    manifest.runs = [r for r in manifest.runs if not (r.variant == "alt" and r.seed == 1)]
    manifest.runs = [
        r for r in manifest.runs if not (r.variant == "rl" and r.train_track == "track4")
    ]
    OmegaConf.save(manifest, results_folder / "experiment.yaml")
    with pytest.raises(ValueError, match=r"different train tracks or seeds") as error:
        build_summary(results_folder)
    message = str(error.value)
    assert "alt/track1/seed1" in message and "alt/track3/seed1" in message
    assert "rl/track4/seed0" in message and "seeds=2" in message
    # Only the cells some variant ran are asked for: nobody ran track4 at seed 1.
    assert "track4/seed1" not in message and "rl/track1" not in message


def test_seeds_reports_the_first_seeds_of_a_grid_whose_later_seeds_are_unfinished(
    results_folder, capsys
):
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    manifest.runs = [r for r in manifest.runs if not (r.variant == "alt" and r.seed == 1)]
    OmegaConf.save(manifest, results_folder / "experiment.yaml")
    with pytest.raises(ValueError, match=r"different train tracks or seeds"):
        build_summary(results_folder)
    main([str(results_folder), "--seeds", "1"])
    out = results_folder / "seeds-1"
    assert f"wrote {out / 'table1.md'}" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 8  # 2 variants x 4 train tracks, seed 0 only
    assert not (results_folder / "table1.md").exists()  # the full report is left alone


def test_seeds_below_one_is_refused_naming_the_value(results_folder):
    with pytest.raises(ValueError, match=r"seeds=0: expected a count of seeds >= 1"):
        build_summary(results_folder, seeds=0)


@pytest.mark.parametrize(("manifest_seeds", "report_seeds", "reported"), [(1, None, 2), (2, 1, 1)])
def test_the_seed_count_is_that_of_the_runs_reported_not_the_last_launch(
    results_folder, manifest_seeds, report_seeds, reported
):
    # A launch with seeds=1 (seed 0's missing runs) leaves seeds: 1 in a 2-seed grid's manifest.
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    manifest.seeds = manifest_seeds
    OmegaConf.save(manifest, results_folder / "experiment.yaml")
    paths = write_report(results_folder, report_seeds)
    assert json.loads(paths["summary"].read_text())["seeds"] == reported
    assert f"{reported} seed(s) x 4 train tracks, {8 * reported} runs" in paths["table"].read_text()


def test_a_one_seed_report_gives_no_intervals_rather_than_zero_width_ones(results_folder):
    paths = write_report(results_folder, seeds=1)
    summary = json.loads(paths["summary"].read_text())
    assert summary["final"]["alt"]["test"]["iqm_ci"] == [None, None]
    assert summary["comparisons"][0]["probability_of_improvement_test_ci"] == [None, None]
    table = paths["table"].read_text()
    assert "P(alt > rl) on test = 1.00 (no CI: one run a task)" in table
    # The finding, 2 variants x 2 scores, and the two checks of fig3's claims on alt and rl.
    assert table.count("(no CI: one run a task)") == 1 + 2 * 2 + 2
    assert "alt > rl on test pairs: P = 1.00 (no CI: one run a task), not resolved" in table


def _with_claims(folder, claims):
    manifest = OmegaConf.load(folder / "experiment.yaml")
    manifest.claims = claims
    OmegaConf.save(manifest, folder / "experiment.yaml")


def test_each_claim_gets_a_verdict_from_the_interval_of_its_checks(results_folder):
    _with_claims(
        results_folder,
        [
            {"claim": "alt generalises better", "expect": ["alt > rl on test"]},
            {"claim": "rl generalises better", "expect": ["rl > alt on test"]},
            {"claim": "alt learns faster", "expect": ["alt > rl on speed", "alt > rl on train"]},
            {"claim": "about another variant", "expect": ["sim > rl on test"]},
        ],
    )
    claims = {c["claim"]: c for c in build_summary(results_folder)["claims"]}
    better = claims["alt generalises better"]
    assert better["verdict"] == "holds" and better["checks"][0]["ci"][0] > 0.5
    assert claims["rl generalises better"]["verdict"] == "contradicted"
    assert claims["rl generalises better"]["checks"][0]["verdict"] == "reversed"
    assert [c["verdict"] for c in claims["alt learns faster"]["checks"]] == ["holds", "holds"]
    assert claims["about another variant"]["checks"] == []
    assert claims["about another variant"]["verdict"].startswith("not tested")
    table = write_report(results_folder)["table"].read_text()
    assert "- **alt learns faster**: holds (holds 2 of 2 checks)" in table


def test_claims_the_experiment_calls_ours_are_not_headed_as_the_papers(results_folder):
    assert "## The paper's claims (§V)" in write_report(results_folder)["table"].read_text()
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    manifest.claims_by = "ours"  # e.g. dynamic scaling, which §V leaves to future work
    OmegaConf.save(manifest, results_folder / "experiment.yaml")
    paths = write_report(results_folder)
    table = paths["table"].read_text()
    assert "## Our claims (not the paper's)" in table and "paper's claims" not in table
    assert json.loads(paths["summary"].read_text())["claims_by"] == "ours"


def test_an_unknown_claims_by_is_named(results_folder):
    manifest = OmegaConf.load(results_folder / "experiment.yaml")
    manifest.claims_by = "theirs"
    OmegaConf.save(manifest, results_folder / "experiment.yaml")
    with pytest.raises(ValueError, match=r"claims_by='theirs' in fig3: expected one of"):
        build_summary(results_folder)


def test_a_check_two_variants_do_not_separate_is_not_resolved(results_folder):
    # rl against itself: P = 0.5 with a CI around it.
    _with_claims(results_folder, [{"claim": "a tie", "expect": ["rl > rl on test"]}])
    (claim,) = build_summary(results_folder)["claims"]
    low, high = claim["checks"][0]["ci"]
    assert low < 0.5 < high and claim["verdict"] == "not resolved"


def test_a_no_gain_claim_is_contradicted_by_a_gain_and_consistent_without_one(results_folder):
    _with_claims(
        results_folder,
        [
            {"claim": "alt gains nothing", "expect_no_gain": ["alt > rl on test"]},
            {"claim": "rl gains nothing", "expect_no_gain": ["rl > alt on test"]},
        ],
    )
    claims = {c["claim"]: c for c in build_summary(results_folder)["claims"]}
    assert claims["alt gains nothing"]["verdict"] == "contradicted"
    rl = claims["rl gains nothing"]
    assert rl["verdict"] == "consistent (no check shows a gain)"
    assert rl["checks"][0]["verdict"] == "reversed"  # the check itself reads as any other


def test_a_claim_with_both_or_neither_expectation_is_named(results_folder):
    check = ["alt > rl on test"]
    for claim in ({"claim": "c"}, {"claim": "c", "expect": check, "expect_no_gain": check}):
        _with_claims(results_folder, [claim])
        with pytest.raises(ValueError, match="claim 'c': expected one of expect or expect_no"):
            build_summary(results_folder)


def test_a_malformed_check_is_named(results_folder):
    _with_claims(results_folder, [{"claim": "vague", "expect": ["alt beats rl"]}])
    with pytest.raises(ValueError, match="check 'alt beats rl' is not"):
        build_summary(results_folder)


def test_variants_reports_the_variants_whose_runs_are_in_while_others_run(results_folder, capsys):
    for track in ("track1", "track2"):  # alt's seed 1 is still running on two tracks
        (results_folder / "alt" / track / "seed1" / "eval.jsonl").unlink()
    with pytest.raises(ValueError, match=r"2 of 16 runs are missing"):
        build_summary(results_folder)
    main([str(results_folder), "--variants", "rl"])
    out = results_folder / "variants-rl"  # not rl/, the folder of rl's runs
    assert f"wrote {out / 'table1.md'}" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["variants"] == ["rl"] and summary["runs"] == 8 and summary["seeds"] == 2
    assert summary["comparisons"] == []  # its compare pair (alt, rl) is not in the report
    # The scale is that of the runs reported: rl's best episode is 1 on its tracks.
    assert summary["scales"]["track1"] == pytest.approx({"zero": 0.05, "one": 5.1})
    assert not (results_folder / "table1.md").exists()  # the full report is left alone
    # With --seeds, alt's seed 0 is complete too; the folder names both selections.
    paths = write_report(results_folder, seeds=1, variants=["rl"])
    assert paths["table"] == results_folder / "seeds-1-variants-rl" / "table1.md"


def test_variants_of_every_variant_is_the_whole_report_in_manifest_order(results_folder):
    paths = write_report(results_folder, variants=["alt", "rl"])
    assert paths["table"] == results_folder / "table1.md"
    assert json.loads(paths["summary"].read_text())["variants"] == ["rl", "alt"]


@pytest.mark.parametrize("variants", [["rl", "csrl"], []])
def test_a_variant_not_in_the_folder_is_refused_naming_it(results_folder, variants):
    with pytest.raises(
        ValueError,
        match=re.escape(f"variants={variants!r}: expected one or more of this folder's variants ")
        + re.escape("['rl', 'alt']"),
    ):
        build_summary(results_folder, variants=variants)


def test_stalled_counts_the_test_pairs_under_half_a_reward_a_step_at_the_last_evaluation(
    results_folder,
):
    path = results_folder / "rl" / "track1" / "seed0" / "eval.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()]
    last = max(r["env_steps"] for r in records)
    for record in records:
        if record["track"] == "track2":  # stalls at the end; a low first evaluation is past
            record["mean_reward"] = 0.3 if record["env_steps"] == last else -1.0
        elif record["env_steps"] < last:
            record["mean_reward"] = -1.0
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    paths = write_report(results_folder)
    final = json.loads(paths["summary"].read_text())["final"]
    assert final["rl"]["test"]["stalled"] == {"below_reward": 0.5, "pairs": 1, "of": 24}
    assert final["alt"]["test"]["stalled"]["pairs"] == 0
    table = paths["table"].read_text()
    assert "test pairs under 0.5 reward/step |" in table
    assert table.splitlines()[table.splitlines().index("## Final performance") + 4].endswith(
        "| 1 of 24 |"
    )


def test_table_i_counts_the_wins_on_the_train_tracks_apart_from_the_test_pairs(results_folder):
    for seed in range(2):  # rl ahead on its train track1 only, alt everywhere else
        path = results_folder / "rl" / "track1" / f"seed{seed}" / "episodes.jsonl"
        episodes = [json.loads(line) for line in path.read_text().splitlines()]
        episodes[-1]["mean_reward"] = 20.0 + seed
        path.write_text("".join(json.dumps(e) + "\n" for e in episodes))
    findings = json.loads(write_report(results_folder)["summary"].read_text())["findings"]
    assert findings[-2:] == [
        "Table I: best test variant per pair: alt 12 (of 12); "
        "12 separated from the runner-up by non-overlapping 95% CIs",
        "Table I: best train variant per track: alt 3, rl 1 (of 4); "
        "4 separated from the runner-up by non-overlapping 95% CIs",
    ]
