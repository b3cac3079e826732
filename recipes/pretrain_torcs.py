"""Pre-training (§V): collect on the fifth track, pre-train the representation, then learn on-line.

python recipes/pretrain_torcs.py                          # srl+rl pre-training, then alt
python recipes/pretrain_torcs.py pretrain.objective=srl method=fixed
python recipes/pretrain_torcs.py method=rl budget=smoke
"""

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from torchrl_srl.integration.pretraining import pretrain_and_train


@hydra.main(config_path="config", config_name="pretrain_torcs", version_base="1.3")
def main(cfg: DictConfig) -> None:
    result = pretrain_and_train(cfg, run_dir=cfg.run_dir or HydraConfig.get().runtime.output_dir)
    print(
        f"done: {result['env_steps']} env steps, {result['num_updates']} updates in {result['run_dir']}"
    )


if __name__ == "__main__":
    main()
