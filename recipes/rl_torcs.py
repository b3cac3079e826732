"""rl (§II-A, eq. 2): double DQN on the shared multimodal encoder, no SRL terms.

python recipes/rl_torcs.py                       # the procedural stand-in, paper settings
python recipes/rl_torcs.py buffer.sample_reuse=32  # §V's experience-reuse study
python recipes/rl_torcs.py tracks=torcs 'env.modalities=[track,car]'  # real TORCS, console mode
python recipes/rl_torcs.py budget=smoke
"""

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.training.recipe import run_recipe


@hydra.main(config_path="config", config_name="rl_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_recipe(cfg)


if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
