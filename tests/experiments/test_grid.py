import pytest
from omegaconf import OmegaConf

from tests.experiments.conftest import CONFIG_DIR
from torchrl_srl.experiments.grid import expand_grid, experiment_names, load_experiment
from torchrl_srl.experiments.manifest import read_manifest, relaunch_command, write_manifest
from torchrl_srl.experiments.report import CHECK


def _grid(name, tmp_path, **kwargs):
    experiment = load_experiment(CONFIG_DIR, name)
    return expand_grid(
        CONFIG_DIR, experiment, seeds=2, budget="short", results_root=tmp_path, **kwargs
    )


def test_the_papers_experiments_are_named_configs():
    assert set(experiment_names(CONFIG_DIR)) >= {"fig3", "table1", "fig4", "fig5", "fig6", "csrl"}


def test_fig3_is_each_variant_on_each_train_track_tested_on_the_other_three(tmp_path):
    runs = _grid("fig3", tmp_path)
    assert len(runs) == 4 * 4 * 2
    alt = next(r for r in runs if r.run_id == "fig3-short/alt_noqfix/track2/seed1")
    assert alt.recipe == "alt_torcs"
    assert set(alt.overrides) >= {
        "srl.qfix_coef=0",
        "budget=short",
        "env.train_track=track2",
        "env.test_tracks=[track1,track3,track4]",
        "seed=1",
    }


def test_shared_variants_are_the_same_run_in_the_owning_experiments_folder(tmp_path):
    fig3 = {r.run_id: r for r in _grid("fig3", tmp_path)}
    fig4 = _grid("fig4", tmp_path)
    shared = [r for r in fig4 if r.variant in ("rl", "alt")]
    assert len(shared) == 16 and all(fig3[r.run_id] == r for r in shared)
    assert {r.run_id.split("/")[0] for r in fig4} == {"fig3-short", "fig4-short"}
    table1 = _grid("table1", tmp_path)
    assert all(r.run_id in fig3 for r in table1)


def test_fig6_collects_one_dataset_first_and_every_run_reads_it(tmp_path):
    runs = _grid("fig6", tmp_path)
    dataset, rest = runs[0], runs[1:]
    assert dataset.run_id == "fig6-short/dataset"
    assert sum(r.variant == "dataset" for r in runs) == 1
    pretrained = [r for r in rest if r.recipe == "pretrain_torcs"]
    assert len(pretrained) == 6 * 4 * 2
    assert all(f"pretrain.dataset='{tmp_path / dataset.run_id}'" in r.overrides for r in pretrained)
    assert all(r.records_subdir == "train" for r in pretrained)


def test_csrl_and_fig5_variants(tmp_path):
    csrl = _grid("csrl", tmp_path)
    assert {o for r in csrl for o in r.overrides if o.startswith("srl.srl_coef")} == {
        "srl.srl_coef=0.25",
        "srl.srl_coef=0.05",
    }
    fig5 = _grid("fig5", tmp_path, variants=["alt_no_temporal"], train_tracks=["track1"])
    (terms,) = {o for r in fig5 for o in r.overrides if o.startswith("srl.terms")}
    assert terms == "srl.terms=[autoencoding_pixels,autoencoding_track,reward_prediction]"


def _terms_of(runs, variant):
    (terms,) = {o for r in runs if r.variant == variant for o in r.overrides if "srl.terms" in o}
    return terms.removeprefix("srl.terms=[").removesuffix("]").split(",")


def test_without_the_camera_each_ablation_trains_exactly_the_terms_its_sensors_have(tmp_path):
    ablations = [v for v in load_experiment(CONFIG_DIR, "fig5").variants if v.startswith("alt_")]
    runs = _grid("fig5", tmp_path, variants=ablations, modalities=["track", "car"])
    vector_terms = [
        "autoencoding_track",
        "reward_prediction",
        "slowness",
        "diversity",
        "inverse_dynamics",
        "forward_dynamics",
    ]
    for variant in ablations:
        terms = _terms_of(runs, variant)
        assert "autoencoding_pixels" not in terms, variant  # no camera, no pixel decoder
        assert set(terms) < set(vector_terms), variant  # each drops at least one term it has
    assert _terms_of(runs, "alt_no_autoencoding") == vector_terms[1:]
    assert _terms_of(runs, "alt_no_temporal") == ["autoencoding_track", "reward_prediction"]
    assert _terms_of(runs, "alt_no_dynamics") == vector_terms[:4]
    with_camera = _grid("fig5", tmp_path, variants=["alt_no_autoencoding"])
    assert "autoencoding" not in ",".join(_terms_of(with_camera, "alt_no_autoencoding"))


def test_an_ablation_that_drops_nothing_its_sensors_have_is_refused(tmp_path):
    experiment = OmegaConf.create(
        {
            "name": "pixels_off",
            "figure": "fig5",
            "variants": {
                "alt_no_pixels": {"recipe": "alt_torcs", "without": ["autoencoding_pixels"]}
            },
        }
    )
    with pytest.raises(ValueError, match="drops none of the terms the sensors"):
        expand_grid(
            CONFIG_DIR,
            experiment,
            seeds=1,
            budget="short",
            results_root=tmp_path,
            modalities=["track", "car"],
        )


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda p: _grid("fig9", p), "unknown experiment 'fig9'.*'fig3'"),
        (
            lambda p: _grid("fig3", p, variants=["alt", "dqn"]),
            "unknown variant 'dqn'.*'alt_noqfix'",
        ),
        (lambda p: _grid("fig3", p, train_tracks=["track7"]), "track7.*'track1'"),
    ],
)
def test_unknown_names_list_the_known_ones(call, named, tmp_path):
    with pytest.raises(ValueError, match=named):
        call(tmp_path)


def test_a_track_set_brings_its_own_pool_folder_and_recipe_group(tmp_path):
    runs = _grid("fig3", tmp_path, tracks="torcs")
    assert len(runs) == 4 * 4 * 2
    rl = next(r for r in runs if r.run_id == "fig3-torcs-short/rl/e-track-3/seed0")
    assert set(rl.overrides) >= {
        "tracks=torcs",
        "env.train_track=e-track-3",
        "env.test_tracks=[g-track-1,e-track-2,e-track-4]",
    }
    assert {r.train_track for r in runs} == {"g-track-1", "e-track-2", "e-track-3", "e-track-4"}
    # The stand-in keeps its folder names: results committed before track sets stay valid.
    assert all(r.run_id.startswith("fig3-short/") for r in _grid("fig3", tmp_path))


def test_an_unknown_track_set_or_a_track_outside_its_pool_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"unknown tracks 'nurburgring'.*'procedural', 'torcs'"):
        _grid("fig3", tmp_path, tracks="nurburgring")
    with pytest.raises(ValueError, match=r"unknown train tracks \['track1'\].*g-track-1"):
        _grid("fig3", tmp_path, tracks="torcs", train_tracks=["track1"])


def test_modalities_reach_every_run_and_a_folder_keeps_the_sensors_it_was_launched_with(tmp_path):
    runs = _grid("fig3", tmp_path, tracks="torcs", modalities=["track", "car"])
    assert all("env.modalities=[track,car]" in r.overrides for r in runs)
    assert not any(
        o.startswith("env.modalities") for r in _grid("fig3", tmp_path) for o in r.overrides
    )
    experiment = load_experiment(CONFIG_DIR, "fig3")
    folder = tmp_path / "fig3-torcs-short"
    write_manifest(
        folder, tmp_path, experiment, runs, budget="short", seeds=2, modalities=["track", "car"]
    )
    assert read_manifest(folder).modalities == ["track", "car"]
    # Relaunching with the camera would count the camera-less runs as complete: refused.
    with pytest.raises(ValueError, match=r"modalities=\['track', 'car'\], not None"):
        write_manifest(folder, tmp_path, experiment, runs, budget="short", seeds=2)


def test_the_relaunch_command_names_the_track_set_and_sensors_the_folder_was_launched_with(
    tmp_path,
):
    experiment = load_experiment(CONFIG_DIR, "fig3")
    torcs = _grid("fig3", tmp_path, tracks="torcs", modalities=["track", "car"])
    folder = tmp_path / "fig3-torcs-short"
    write_manifest(
        folder,
        tmp_path,
        experiment,
        torcs,
        budget="short",
        seeds=2,
        modalities=["track", "car"],
        track_set="torcs",
    )
    assert relaunch_command(read_manifest(folder)) == (
        "python recipes/reproduce.py experiment=fig3 budget=short seeds=2 tracks=torcs "
        "'modalities=[track,car]'"
    )
    write_manifest(
        tmp_path / "fig3-short",
        tmp_path,
        experiment,
        _grid("fig3", tmp_path),
        budget="short",
        seeds=2,
    )
    assert relaunch_command(read_manifest(tmp_path / "fig3-short")) == (
        "python recipes/reproduce.py experiment=fig3 budget=short seeds=2"
    )


def test_a_launch_of_some_variants_adds_to_the_folders_manifest_instead_of_replacing_it(tmp_path):
    experiment = load_experiment(CONFIG_DIR, "fig3")
    folder = tmp_path / "fig3-short"
    for variant in ("alt", "rl"):
        runs = _grid("fig3", tmp_path, variants=[variant], train_tracks=["track1"])
        write_manifest(folder, tmp_path, experiment, runs, budget="short", seeds=2)
    manifest = read_manifest(folder)
    assert list(manifest.variants) == ["rl", "alt"]  # the experiment's order
    assert [r.dir for r in manifest.runs] == [
        "rl/track1/seed0",
        "rl/track1/seed1",
        "alt/track1/seed0",
        "alt/track1/seed1",
    ]


@pytest.mark.parametrize("name", experiment_names(CONFIG_DIR))
def test_every_claim_check_compares_two_variants_of_its_experiment(name):
    experiment = load_experiment(CONFIG_DIR, name)
    for claim in experiment.get("claims", []):
        (checks,) = [claim[key] for key in ("expect", "expect_no_gain") if key in claim]
        for check in checks:
            match = CHECK.match(check)
            assert match, f"{name}: {claim.claim!r}: {check!r}"
            assert {*match.group(1, 2)} <= {*experiment.variants}, f"{name}: {check!r}"


def test_the_manifest_says_whose_claims_the_experiment_checks(tmp_path):
    for name, by in (("fig3", "paper"), ("dynamic", "ours")):
        experiment = load_experiment(CONFIG_DIR, name)
        runs = _grid(name, tmp_path, train_tracks=["track1"])
        write_manifest(tmp_path / name, tmp_path, experiment, runs, budget="short", seeds=2)
        assert read_manifest(tmp_path / name).claims_by == by


def test_augment_shifts_its_own_runs_pixels_and_shares_fig3s_rl_and_alt(tmp_path):
    fig3 = {r.run_id for r in _grid("fig3", tmp_path)}
    runs = _grid("augment", tmp_path)
    own = [r for r in runs if r.variant in ("rl_shift", "alt_shift")]
    assert len(own) == 2 * 4 * 2 and all("buffer.random_shift=4" in r.overrides for r in own)
    assert {r.recipe for r in own} == {"rl_torcs", "alt_torcs"}
    assert all(r.run_id in fig3 for r in runs if r.variant in ("rl", "alt"))


def test_the_dynamic_experiment_scales_sim_and_alt_dynamically_beside_fig3s_runs(tmp_path):
    runs = _grid("dynamic", tmp_path)
    own = [r for r in runs if r.variant.endswith("_dynamic")]
    assert len(own) == 2 * 4 * 2 and all("srl.coefs=dynamic" in r.overrides for r in own)
    shared = [r for r in runs if r.variant in ("sim", "alt")]
    assert {r.run_id.split("/")[0] for r in shared} == {"fig3-short"}
