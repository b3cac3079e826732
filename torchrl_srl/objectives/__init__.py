"""TorchRL LossModules, one per objective of the paper (§II, §III), and their composition.

One file per equation: :mod:`.autoencoding` (3), :mod:`.reward_prediction` (4), :mod:`.slowness`
(5), :mod:`.diversity` (6), :mod:`.inverse_dynamics` (7), :mod:`.forward_dynamics` (8),
:mod:`.qfix` (11); :mod:`.composition` holds eq. (9)/(10) (:class:`SRLLoss`),
:mod:`.calibration` the c_i rule of §III-A, :mod:`.registry` the terms by name
(``srl.terms``) and :mod:`.terms` the terms with fresh heads for any agent
(:func:`make_srl_terms_for`). The RL term (2) is TorchRL's ``DQNLoss`` without its redundant
parameter swaps (:mod:`.dqn`, :func:`make_dqn_loss`).

Every SRL term reads ``embedding`` / ``("next", "embedding")`` written once per batch by
:class:`~torchrl_srl.modules.TransitionEncoder`, returns ``TensorDict(loss_<name>=...)``, and
takes ``probe=True`` (head trains, encoder gets no gradient) and ``reduction``.
"""

from torchrl_srl.objectives.autoencoding import AutoEncodingLoss
from torchrl_srl.objectives.calibration import calibrate_coefficients, embedding_gradient_norms
from torchrl_srl.objectives.composition import (
    PAPER_GAMMA,
    SRLLoss,
    make_dqn_loss,
    sum_losses,
    unique_parameters,
)
from torchrl_srl.objectives.diversity import DiversityLoss
from torchrl_srl.objectives.dqn import DoubleDQNLoss
from torchrl_srl.objectives.dynamic import DynamicLossScaling
from torchrl_srl.objectives.forward_dynamics import ForwardDynamicsLoss
from torchrl_srl.objectives.inverse_dynamics import InverseDynamicsLoss
from torchrl_srl.objectives.qfix import QFixLoss
from torchrl_srl.objectives.registry import (
    PAPER_TERMS,
    SRL_TERMS,
    SRLTerm,
    make_srl_terms,
    register_srl_term,
    supported_terms,
)
from torchrl_srl.objectives.reward_prediction import RewardPredictionLoss
from torchrl_srl.objectives.slowness import SlownessLoss
from torchrl_srl.objectives.terms import AGENT_TERMS, make_srl_terms_for

__all__ = [
    "AGENT_TERMS",
    "PAPER_GAMMA",
    "PAPER_TERMS",
    "SRL_TERMS",
    "AutoEncodingLoss",
    "DiversityLoss",
    "DoubleDQNLoss",
    "DynamicLossScaling",
    "ForwardDynamicsLoss",
    "InverseDynamicsLoss",
    "QFixLoss",
    "RewardPredictionLoss",
    "SRLLoss",
    "SRLTerm",
    "SlownessLoss",
    "calibrate_coefficients",
    "embedding_gradient_norms",
    "make_dqn_loss",
    "make_srl_terms",
    "make_srl_terms_for",
    "register_srl_term",
    "sum_losses",
    "supported_terms",
    "unique_parameters",
]
