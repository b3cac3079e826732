"""What an embedding holds about the true state: linear-probe R^2, KNN-MSE and GTC.

Plain tensor functions on ``embedding`` (N, D) and ``truth`` (N, Q) matrices, one row per state.
They compute in float64 (the inputs may be any float dtype) and return float64 tensors.

- :class:`LinearProbe`: closed-form ridge regression from the embedding to each ground-truth
  quantity; :meth:`LinearProbe.r2` is its coefficient of determination on any set of states.
- :func:`knn_mse` (S-RL Toolbox, Raffin et al. 2018): for each state, the mean squared
  ground-truth distance to its k nearest neighbours in embedding space, averaged over states.
- :func:`ground_truth_correlation` (GTC, ibid.): per quantity, the largest absolute Pearson
  correlation with any single embedding dimension.

A quantity that is constant on the evaluated states has no variance to explain: its R^2 and GTC
are NaN. An embedding dimension that is constant carries nothing: it counts as uncorrelated.
"""

from __future__ import annotations

import torch

#: Ridge strength of the probes, on standardised embedding dimensions. It only keeps the solve
#: well posed where dimensions are collinear: a direction holding less than ~1e-6 of the
#: embedding's variance (about float32's resolution) is shrunk, anything above is read as is
#: (a probe with 2000 states and 30 dimensions barely overfits; the test tracks are held out).
PROBE_RIDGE = 1e-6
#: Relative spread below which a column counts as constant (float32 inputs carry ~1e-7 noise).
_CONSTANT_RTOL = 1e-6


def _matrices(embedding: torch.Tensor, truth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    if embedding.ndim != 2 or truth.ndim != 2:
        raise ValueError(
            f"expected embedding (N, D) and truth (N, Q) matrices, got shapes "
            f"{tuple(embedding.shape)} and {tuple(truth.shape)}"
        )
    if embedding.shape[0] != truth.shape[0]:
        raise ValueError(
            f"embedding has {embedding.shape[0]} states but truth has {truth.shape[0]}: "
            "expected one row of each per state"
        )
    if embedding.shape[0] < 2:
        raise ValueError(f"need at least 2 states, got {embedding.shape[0]}")
    return embedding.double(), truth.double()


def _spread(columns: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per-column mean, standard deviation and whether the column is (numerically) constant."""
    mean = columns.mean(0)
    std = columns.std(0, correction=0)
    constant = std <= _CONSTANT_RTOL * (1.0 + mean.abs())
    return mean, std, constant


class LinearProbe:
    """Ridge regression truth ~ embedding, fitted in closed form on one set of states.

    The embedding dimensions are standardised with the fitting set's statistics, then
    W = (Z^T Z / N + ridge I)^-1 Z^T (Y - mean Y) / N, so ``ridge`` is scale-free: the same value
    shrinks every dimension alike whatever the embedding's units. Constant dimensions are left at
    zero weight.
    """

    def __init__(self, embedding: torch.Tensor, truth: torch.Tensor, *, ridge: float = PROBE_RIDGE):
        if not ridge > 0:
            raise ValueError(f"ridge must be > 0 (it keeps the solve well posed), got {ridge!r}")
        embedding, truth = _matrices(embedding, truth)
        self.mean, std, constant = _spread(embedding)
        self.scale = torch.where(constant, torch.ones_like(std), std)
        features = (embedding - self.mean) / self.scale
        self.truth_mean = truth.mean(0)
        n, d = features.shape
        eye = torch.eye(d, dtype=features.dtype, device=features.device)
        gram = features.T @ features / n + ridge * eye
        self.weight = torch.linalg.solve(gram, features.T @ (truth - self.truth_mean) / n)

    def predict(self, embedding: torch.Tensor) -> torch.Tensor:
        return ((embedding.double() - self.mean) / self.scale) @ self.weight + self.truth_mean

    def r2(self, embedding: torch.Tensor, truth: torch.Tensor) -> torch.Tensor:
        """(Q,) R^2 = 1 - SSE / SST per quantity on these states (SST about their own mean).

        1 is a perfect linear read-out, 0 no better than the states' mean, below 0 worse (a
        probe fitted on one track can be, on another). NaN where the quantity is constant.
        """
        embedding, truth = _matrices(embedding, truth)
        residual = (truth - self.predict(embedding)).pow(2).sum(0)
        mean, _, constant = _spread(truth)
        total = (truth - mean).pow(2).sum(0)
        r2 = 1.0 - residual / torch.where(constant, torch.ones_like(total), total)
        return torch.where(constant, torch.full_like(r2, float("nan")), r2)


def knn_mse(
    embedding: torch.Tensor, truth: torch.Tensor, *, k: int = 5, chunk: int = 1024
) -> torch.Tensor:
    """Mean over states of the mean squared ground-truth distance to their k nearest neighbours.

    Neighbours are the k other states closest in Euclidean embedding distance (the state itself
    excluded); the distance between their ``truth`` rows is squared Euclidean, summed over the Q
    quantities, in whatever units ``truth`` is given. Low is good: states the embedding puts
    close together are close in the true state. Rows are processed ``chunk`` at a time, so the
    memory is chunk x N, not N x N.
    """
    embedding, truth = _matrices(embedding, truth)
    n = embedding.shape[0]
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k < n:
        raise ValueError(f"k must be an int in [1, {n - 1}] for {n} states, got {k!r}")
    total = torch.zeros((), dtype=torch.float64, device=embedding.device)
    for start in range(0, n, chunk):
        rows = slice(start, min(start + chunk, n))
        distance = torch.cdist(embedding[rows], embedding)
        own = torch.arange(rows.start, rows.stop, device=embedding.device)
        distance[own - start, own] = float("inf")
        neighbours = distance.topk(k, dim=1, largest=False).indices
        gap = truth[neighbours] - truth[rows, None]
        total += gap.pow(2).sum(-1).mean(1).sum()
    return total / n


def ground_truth_correlation(embedding: torch.Tensor, truth: torch.Tensor) -> torch.Tensor:
    """(Q,) per quantity max over embedding dimensions d of |corr(embedding_d, truth_q)|.

    1 when some dimension is an affine function of the quantity; NaN where the quantity is
    constant; 0 when every embedding dimension is constant.
    """
    embedding, truth = _matrices(embedding, truth)
    e_mean, e_std, e_constant = _spread(embedding)
    t_mean, t_std, t_constant = _spread(truth)
    e = (embedding - e_mean) / torch.where(e_constant, torch.ones_like(e_std), e_std)
    t = (truth - t_mean) / torch.where(t_constant, torch.ones_like(t_std), t_std)
    correlation = (e.T @ t / embedding.shape[0]).abs()  # (D, Q)
    correlation[e_constant] = 0.0
    best = correlation.amax(0).clamp(max=1.0)  # rounding can overshoot 1 by ~1e-16
    return torch.where(t_constant, torch.full_like(best, float("nan")), best)
