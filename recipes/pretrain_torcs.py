"""Pre-training (§V): collect on the fifth track, pre-train the representation, then learn on-line.

python recipes/pretrain_torcs.py                          # srl+rl pre-training, then alt
python recipes/pretrain_torcs.py pretrain.objective=srl method=fixed
python recipes/pretrain_torcs.py tracks=torcs  # real TORCS: collect on forza
python recipes/pretrain_torcs.py method=rl budget=smoke
"""

import hydra
from omegaconf import DictConfig

from torchrl_srl.errors import run_main
from torchrl_srl.training.pretraining import check_pretraining, pretrain_and_train
from torchrl_srl.training.recipe import run_recipe


@hydra.main(config_path="config", config_name="pretrain_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_recipe(cfg, pretrain_and_train, check_pretraining)


if __name__ == "__main__":
    run_main(main)  # a directory argument naming a file: one short message
