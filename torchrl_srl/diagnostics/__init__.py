"""Representation diagnostics: linear probes, KNN-MSE and GTC of the embedding vs. the true state.

See docs/diagnostics.md. :func:`diagnose_rollouts` computes them for an evaluation,
:func:`~torchrl_srl.experiments.evaluate.diagnose_run` for a saved run
(``python -m torchrl_srl.diagnostics <run dir>``). Metrics only: the package imports neither
``torchrl_srl.training`` nor ``torchrl_srl.experiments`` (its command line, ``__main__``, drives
a saved run through the latter).
"""

from torchrl_srl.diagnostics.ground_truth import QUANTITIES, ground_truth
from torchrl_srl.diagnostics.metrics import (
    PROBE_RIDGE,
    LinearProbe,
    ground_truth_correlation,
    knn_mse,
)
from torchrl_srl.diagnostics.representation import (
    KNN_NEIGHBOURS,
    NO_DIAGNOSTICS,
    RepresentationDiagnostics,
    diagnose,
    diagnose_rollouts,
    encode,
    replay_sample,
)

__all__ = [
    "KNN_NEIGHBOURS",
    "NO_DIAGNOSTICS",
    "PROBE_RIDGE",
    "QUANTITIES",
    "LinearProbe",
    "RepresentationDiagnostics",
    "diagnose",
    "diagnose_rollouts",
    "encode",
    "ground_truth",
    "ground_truth_correlation",
    "knn_mse",
    "replay_sample",
]
