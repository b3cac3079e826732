"""The run harness: one training run of the paper's protocol (collect, store, update, evaluate,
save), its env factory, evaluation, checkpoints, the pre-training driver and the recipe glue."""

from torchrl_srl.training.loop import train
from torchrl_srl.training.validation import validate_config

__all__ = ["train", "validate_config"]
