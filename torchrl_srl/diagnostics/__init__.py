"""Representation diagnostics: linear probes, KNN-MSE and GTC of the embedding vs. the true state.

See docs/diagnostics.md. :func:`diagnose_rollouts` computes them for an evaluation, the saved-run
driver ``experiments.evaluate.diagnose_run`` for a saved run (``python -m
torchrl_srl.diagnostics <run dir>``). Metrics only: no module here but the command line
(``__main__``) imports the harness (``training``) or the drivers (``experiments``).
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
