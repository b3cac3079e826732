from omegaconf import OmegaConf

from tests.experiments.conftest import CONFIG_DIR
from torchrl_srl.experiments.coefs import load_coefs_table, with_shared_coefs
from torchrl_srl.experiments.grid import RunSpec
from torchrl_srl.experiments.status import RunState, job_overrides, run_state

SPEC = RunSpec("fig3-short/alt/track1/seed0", "alt_torcs", ("budget=short",), "alt", "track1", 0)


def test_a_finished_run_is_complete_and_never_relaunched(tmp_path):
    run = tmp_path / SPEC.run_id
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "latest").write_text("step_000000000600")
    (run / "model.pt").write_bytes(b"")
    assert run_state(tmp_path, SPEC) is RunState.COMPLETE


def test_a_killed_run_resumes_from_its_checkpoint(tmp_path):
    run = tmp_path / SPEC.run_id
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "latest").write_text("step_000000000300")
    assert run_state(tmp_path, SPEC) is RunState.RESUMABLE
    assert job_overrides(tmp_path, SPEC)[-1] == f"resume='{run}'"


def test_a_run_with_a_checkpoint_but_no_pointer_resumes_instead_of_losing_its_records(tmp_path):
    run = tmp_path / SPEC.run_id
    (run / "checkpoints" / "step_000000000300").mkdir(parents=True)
    (run / "episodes.jsonl").write_text('{"episode": 0}\n')
    assert run_state(tmp_path, SPEC) is RunState.RESUMABLE
    assert job_overrides(tmp_path, SPEC)[-1] == f"resume='{run}'"
    assert (run / "episodes.jsonl").exists()


def test_a_run_killed_before_its_first_checkpoint_restarts_without_its_partial_records(tmp_path):
    run = tmp_path / SPEC.run_id
    run.mkdir(parents=True)
    (run / "episodes.jsonl").write_text('{"episode": 0}\n')
    assert run_state(tmp_path, SPEC) is RunState.FRESH
    overrides = job_overrides(tmp_path, SPEC)
    assert overrides == ["budget=short", f"run_dir='{run}'"]
    assert not run.exists()


def test_the_shared_table_replaces_auto_only_for_the_terms_a_run_has():
    table = load_coefs_table(CONFIG_DIR, "procedural_pixels_track_car")
    cfg = OmegaConf.create(
        {
            "method": "alt",
            "env": {"modalities": ["track", "car"]},
            "srl": {
                "terms": ["autoencoding_pixels", "autoencoding_track", "slowness"],
                "coefs": "auto",
                "qfix_coef": 0,
            },
        }
    )
    shared = with_shared_coefs(cfg, table)
    assert dict(shared.srl.coefs) == {
        "autoencoding_track": table.coefs.autoencoding_track,
        "slowness": table.coefs.slowness,
    }
    assert shared.srl.qfix_coef == 0  # alt without Q-fix keeps its c_Qfix = 0


def test_a_killed_pretraining_run_resumes_as_a_whole(tmp_path):
    spec = RunSpec("fig6-short/srl_alt/track1/seed0", "pretrain_torcs", (), "srl_alt", "track1", 0)
    run = tmp_path / spec.run_id
    (run / "train" / "checkpoints").mkdir(parents=True)
    (run / "train" / "checkpoints" / "latest").write_text("step_000000000300")
    assert run_state(tmp_path, spec) is RunState.RESUMABLE
    assert job_overrides(tmp_path, spec)[-1] == f"resume='{run}'"
    (run / "train" / "model.pt").write_bytes(b"")
    assert run_state(tmp_path, spec) is RunState.COMPLETE


def test_an_exported_run_is_complete_so_a_launch_into_committed_results_keeps_them(tmp_path):
    run = tmp_path / SPEC.run_id
    run.mkdir(parents=True)
    (run / "episodes.jsonl").write_text('{"episode": 0}\n')
    (run / "best_parameters.pt").write_bytes(b"")
    assert run_state(tmp_path, SPEC) is RunState.COMPLETE
    assert (run / "episodes.jsonl").exists()
