"""sac: TorchRL's SACLoss plus c_SRL times the weighted SRL terms (as sim, eq. 9), on continuous
actions (steering, acceleration/brake), one step per batch. The paper's stated future work.

python recipes/sac_torcs.py                      # the procedural stand-in
python recipes/sac_torcs.py srl.terms=[]         # plain SAC on the same encoder
python recipes/sac_torcs.py tracks=torcs 'env.modalities=[track,car]'  # real TORCS, console mode
python recipes/sac_torcs.py budget=smoke
"""

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.training.recipe import run_recipe


@hydra.main(config_path="config", config_name="sac_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_recipe(cfg)


if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
