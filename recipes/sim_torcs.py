"""sim (§III-A, eq. 9): the RL loss plus c_SRL times the weighted SRL terms, one step per batch.

python recipes/sim_torcs.py                      # the procedural stand-in, paper settings
python recipes/sim_torcs.py srl.srl_coef=0.05    # §V's sensitivity study
python recipes/sim_torcs.py tracks=torcs 'env.modalities=[track,car]'  # real TORCS, console mode
python recipes/sim_torcs.py budget=smoke
"""

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.training.recipe import run_recipe


@hydra.main(config_path="config", config_name="sim_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_recipe(cfg)


if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
