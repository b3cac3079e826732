"""alt (§III-B, eq. 10-11): SRL phases with Q-fix alternating with RL phases on the same batches.

    python recipes/rl_torcs.py                      # the procedural stand-in, paper settings
    python recipes/rl_torcs.py srl.qfix_coef=0      # alt without Q-fix
    python recipes/rl_torcs.py env.backend=torcs env.train_track=g-track-1 \
        'env.test_tracks=[e-track-2,e-track-3,e-track-4]'
    python recipes/rl_torcs.py budget=smoke         # the whole pipeline in under 2 minutes
    python recipes/rl_torcs.py resume=runs/rl_torcs/<date>/<time>
"""

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from torchrl_srl.integration.training import train


@hydra.main(config_path="config", config_name="rl_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    result = train(cfg, run_dir=cfg.run_dir or HydraConfig.get().runtime.output_dir)
    print(
        f"done: {result['env_steps']} env steps, {result['num_updates']} updates in {result['run_dir']}"
    )


if __name__ == "__main__":
    main()
