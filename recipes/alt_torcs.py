"""alt (§III-B, eq. 10-11): SRL phases with Q-fix alternating with RL phases on the same batches.

python recipes/alt_torcs.py                      # the procedural stand-in, paper settings
python recipes/alt_torcs.py srl.qfix_coef=0      # alt without Q-fix
python recipes/alt_torcs.py tracks=torcs 'env.modalities=[track,car]'  # real TORCS
python recipes/alt_torcs.py budget=smoke         # the whole pipeline in seconds
python recipes/alt_torcs.py resume=runs/alt_torcs/<date>/<time>
"""

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.training.recipe import run_recipe


@hydra.main(config_path="config", config_name="alt_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_recipe(cfg)


if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
