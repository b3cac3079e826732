"""TorchRL LossModules, one per objective of the paper (§II, §III)."""
