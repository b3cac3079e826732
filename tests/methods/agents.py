"""Small agents and batches shared by the tests of the integration methods."""

import torch

from torchrl_srl.methods import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import PAPER_TERMS

MODALITIES = ("track", "car")
TERMS = [t for t in PAPER_TERMS if t != "autoencoding_pixels"]  # every term the vectors have


def make_updater(method, *, seed=0, **settings):
    """An updater on a fresh vector-observation model (seeded), with every vector SRL term."""
    torch.manual_seed(seed)
    terms = () if method == "rl" else TERMS
    return Updater(make_srl_model(MODALITIES), method, terms=terms, **settings)


class FixedBatches:
    """A stand-in replay buffer whose ``sample(n)`` hands out the first n of fixed experiences,
    so that a test knows exactly which batch an update saw."""

    def __init__(self, experiences):
        self.experiences = experiences

    def sample(self, num_experiences):
        return self.experiences[:num_experiences].clone()
