"""Reproduce one of the paper's grids: every run of the experiment that is not complete yet.

    python recipes/reproduce.py experiment=fig3 budget=short              # runs one at a time
    python recipes/reproduce.py experiment=fig3 budget=short hydra/launcher=joblib  # one per core
    python recipes/reproduce.py experiment=fig5 budget=full hydra/launcher=submitit_slurm \\
        hydra.launcher.partition=<partition> hydra.launcher.timeout_min=1440
    python recipes/reproduce.py experiment=fig4 seeds=1 results_root=/data/srl
    python recipes/reproduce.py experiment=fig3 stop_by=18:00 run_minutes=60  # none cut off

Runs go to <results_root>/<experiment>-<budget>/ (a variant shared with another experiment runs
in that one's folder). Launching again skips complete runs and resumes killed ones. The
figures and Table I come from ``python -m torchrl_srl.experiments.report <folder>``.
"""

from pathlib import Path

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.experiments.launch import launch_pending, run_one

CONFIG_DIR = Path(__file__).resolve().parent / "config"


def reproduce(cfg: DictConfig) -> str | None:
    if cfg.run_id is None:
        launch_pending(cfg, reproduce, CONFIG_DIR)
        return None
    return run_one(cfg, CONFIG_DIR)  # a job launched by launch_pending


main = hydra.main(config_path="config", config_name="reproduce", version_base="1.3")(reproduce)

if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
