"""One c_i table per setting (track set and sensors): which a grid takes, what its runs and
manifest record, and what the report refuses."""

import pytest
from omegaconf import OmegaConf

from tests.experiments.conftest import CONFIG_DIR
from torchrl_srl.experiments.calibrate import main as calibrate
from torchrl_srl.experiments.coefs import (
    load_coefs_table,
    table_name,
    table_sha256,
    with_shared_coefs,
)
from torchrl_srl.experiments.launch import shared_table
from torchrl_srl.experiments.records import load_results


def _launch_cfg(track_set, modalities, coefs="setting"):
    return OmegaConf.create(
        {
            "experiment": {"name": "fig3", "coefs": coefs},
            "track_set": track_set,
            "modalities": modalities,
        }
    )


def test_real_torcs_without_the_camera_takes_its_own_table_not_the_stand_ins():
    name, table = shared_table(_launch_cfg("torcs", ["track", "car"]), CONFIG_DIR)
    assert name == "torcs_track_car"
    stand_in_name, stand_in = shared_table(_launch_cfg("procedural", None), CONFIG_DIR)
    assert stand_in_name == "procedural_pixels_track_car"
    assert table_sha256(table) != table_sha256(stand_in)
    assert "autoencoding_pixels" not in table.coefs  # no camera, no pixel term to weigh


def test_a_setting_without_its_table_stops_naming_the_file_and_the_command():
    with pytest.raises(ValueError) as error:
        shared_table(_launch_cfg("torcs", ["car", "pixels"]), CONFIG_DIR)
    message = str(error.value)
    assert "\n" not in message
    assert "coefs/torcs_pixels_car.yaml" in message
    assert "python -m torchrl_srl.experiments.calibrate --tracks torcs" in message
    assert "--modalities pixels,car" in message


def test_an_experiment_without_shared_coefs_has_none():
    assert shared_table(_launch_cfg("torcs", ["track", "car"], coefs=None), CONFIG_DIR) is None


def test_a_run_records_the_tables_name_and_hash_and_rl_takes_none():
    table = load_coefs_table(CONFIG_DIR, "torcs_track_car")
    cfg = OmegaConf.create(
        {
            "method": "alt",
            "env": {"modalities": ["track", "car"]},
            "srl": {"terms": ["slowness"], "coefs": "auto", "qfix_coef": "auto"},
        }
    )
    shared = with_shared_coefs(cfg, table, "torcs_track_car")
    assert dict(shared.srl.coefs_table) == {
        "name": "torcs_track_car",
        "sha256": table_sha256(table),
    }
    assert shared.srl.qfix_coef == table.qfix_coef
    rl = OmegaConf.merge(cfg, {"method": "rl"})
    assert with_shared_coefs(rl, table, "torcs_track_car") == rl


def test_the_hash_follows_the_values_not_the_files_layout():
    table = load_coefs_table(CONFIG_DIR, "torcs_track_car")
    reordered = OmegaConf.create(
        {"qfix_coef": table.qfix_coef, "coefs": dict(reversed(list(table.coefs.items())))}
    )
    assert table_sha256(reordered) == table_sha256(table)
    changed = OmegaConf.merge(table, {"coefs": {"slowness": 1.0}})
    assert table_sha256(changed) != table_sha256(table)


def test_the_table_name_orders_the_sensors():
    assert table_name("torcs", ["car", "track"]) == "torcs_track_car"


def _record_table(run_dir, method, table):
    config = OmegaConf.load(run_dir / "config.yaml")
    config.method = method
    config.srl = {"coefs_table": table}
    OmegaConf.save(config, run_dir / "config.yaml")


def test_the_report_refuses_a_folder_whose_runs_used_different_tables(results_folder):
    first = {"name": "torcs_track_car", "sha256": "aaaa"}
    for run_dir in results_folder.glob("*/*/seed*"):
        variant = run_dir.parts[-3]
        _record_table(run_dir, variant, None if variant == "rl" else first)
    load_results(results_folder)  # one table (rl has none to record): reported
    odd = results_folder / "alt" / "track2" / "seed1"
    _record_table(odd, "alt", {"name": "procedural_pixels_track_car", "sha256": "bbbb"})
    with pytest.raises(ValueError, match="mixes c_i tables") as error:
        load_results(results_folder)
    assert "procedural_pixels_track_car bbbb" in str(error.value)
    assert "alt/track2/seed1" in str(error.value)


def test_a_run_that_records_no_table_is_the_table_its_values_hash_to(results_folder):
    # Runs made before runs recorded their table (fig3-short's sim and alt) beside runs that
    # record it: reported where their c_i and c_Qfix are the table's, refused where not.
    table = load_coefs_table(CONFIG_DIR, "procedural_pixels_track_car")
    record = {"name": "procedural_pixels_track_car", "sha256": table_sha256(table)}
    for run_dir in results_folder.glob("*/*/seed*"):
        variant = run_dir.parts[-3]
        _record_table(run_dir, variant, None if variant == "rl" else record)
    old = results_folder / "alt" / "track2" / "seed1"
    values = OmegaConf.to_container(table)
    _record_table(old, "alt", None)
    config = OmegaConf.load(old / "config.yaml")
    config.srl = values
    OmegaConf.save(config, old / "config.yaml")
    load_results(results_folder)
    config.srl.coefs.slowness = 1.0
    OmegaConf.save(config, old / "config.yaml")
    with pytest.raises(ValueError, match="mixes c_i tables") as error:
        load_results(results_folder)
    assert "'none recorded': ['alt/track2/seed1']" in str(error.value)


def test_calibrate_writes_the_table_of_the_setting_it_is_given(tmp_path):
    config_dir = tmp_path / "config"
    import shutil

    shutil.copytree(CONFIG_DIR, config_dir)
    calibrate(
        [
            "--config-dir",
            str(config_dir),
            "--modalities",
            "track,car",
            "budget=smoke",
            "buffer.min_size=64",
            "srl.alt_phase_updates=4",
        ]
    )
    path = config_dir / "coefs" / "procedural_track_car.yaml"
    text = path.read_text()
    assert "--tracks procedural --modalities track,car" in text.splitlines()[3]
    table = OmegaConf.load(path).srl
    assert "autoencoding_pixels" not in table.coefs
    assert set(table.coefs) == {
        "autoencoding_track",
        "reward_prediction",
        "slowness",
        "diversity",
        "inverse_dynamics",
        "forward_dynamics",
    }
    assert table.qfix_coef > 0
