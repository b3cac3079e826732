"""The diagnostics' record schema, spelled out independently of the library (the experiment
report reads these exact names)."""

QUANTITIES = (
    "track_pos",
    "angle",
    "speed_mps",
    "distance_m",
    "curvature_ahead_0m",
    "curvature_ahead_50m",
    "curvature_ahead_100m",
)
#: One track's figures, in the order the command line prints them.
FIGURES = (*(f"probe_r2/{q}" for q in QUANTITIES), *(f"gtc/{q}" for q in QUANTITIES), "knn_mse")
#: An eval.jsonl record's ``diagnostics``: its track's figures and the training track's.
RECORD = {*FIGURES, *(f"train/{name}" for name in FIGURES)}
