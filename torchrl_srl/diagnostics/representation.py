"""The representation diagnostics of one evaluation: what the embedding knows about the true state.

The linear probes are fitted on a sample of the training track's states and scored there and on
every test track, so a probe R^2 that holds on the unseen tracks means the embedding encodes that
quantity the same way on tracks the agent never saw. KNN-MSE and GTC are computed per track.
Each track's figures are a flat ``{name: float}`` dict:

- ``probe_r2/<quantity>``: R^2 of the ridge probe (fitted on the training track; in-sample there);
- ``gtc/<quantity>``: the ground-truth correlation;
- ``knn_mse``: KNN-MSE with k = :data:`KNN_NEIGHBOURS`, the ground truth in units of each
  quantity's standard deviation on the training-track sample (so that a unit means the same on
  every track), squared distances summed over the quantities. If embedding neighbours were
  unrelated to the true state it would be about 2 x len(QUANTITIES) on the training track.

``<quantity>`` is one of :data:`~torchrl_srl.diagnostics.ground_truth.QUANTITIES`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data import ReplayBuffer

from torchrl_srl.diagnostics.ground_truth import QUANTITIES, ground_truth
from torchrl_srl.diagnostics.metrics import (
    PROBE_RIDGE,
    LinearProbe,
    ground_truth_correlation,
    knn_mse,
)
from torchrl_srl.envs.constants import STATE_KEY

#: k of KNN-MSE: the S-RL Toolbox's default.
KNN_NEIGHBOURS = 5
#: Observations encoded per encoder call (bounds the pixel encoder's activations).
_ENCODE_CHUNK = 256


@dataclasses.dataclass(frozen=True)
class RepresentationDiagnostics:
    """``train``: figures on the training-track sample; ``tracks``: test track -> figures."""

    train: dict[str, float]
    tracks: dict[str, dict[str, float]]

    def record(self, track: str) -> dict[str, float]:
        """The flat dict an evaluation record of ``track`` carries: the track's own figures
        plus the training track's under ``train/`` (the same in every record of one evaluation)."""
        return {**self.tracks.get(track, {}), **{f"train/{k}": v for k, v in self.train.items()}}

    def scalars(self, train_track: str) -> dict[str, float]:
        """TensorBoard tags ``eval/<track>/<name>`` for every track, the training one included."""
        per_track = {train_track: self.train, **self.tracks}
        return {
            f"eval/{track}/{name}": value
            for track, figures in per_track.items()
            for name, value in figures.items()
        }


#: What an evaluation without diagnostics reports.
NO_DIAGNOSTICS = RepresentationDiagnostics(train={}, tracks={})


def diagnose(
    train_embedding: torch.Tensor,
    train_truth: torch.Tensor,
    tracks: Mapping[str, tuple[torch.Tensor, torch.Tensor]],
) -> RepresentationDiagnostics:
    """The figures from (embedding, truth) matrices, the probes fitted on the training ones.

    ``train_truth`` and each track's truth have the columns of :data:`QUANTITIES`.
    """
    if train_truth.shape[-1] != len(QUANTITIES):
        raise ValueError(
            f"truth has {train_truth.shape[-1]} columns, expected one per quantity {QUANTITIES}"
        )
    probe = LinearProbe(train_embedding, train_truth, ridge=PROBE_RIDGE)
    std = train_truth.double().std(0, correction=0)
    truth_unit = torch.where(std > 0, std, torch.ones_like(std))

    def figures(embedding: torch.Tensor, truth: torch.Tensor) -> dict[str, float]:
        r2 = probe.r2(embedding, truth).tolist()
        gtc = ground_truth_correlation(embedding, truth).tolist()
        out = {f"probe_r2/{q}": v for q, v in zip(QUANTITIES, r2, strict=True)}
        out.update({f"gtc/{q}": v for q, v in zip(QUANTITIES, gtc, strict=True)})
        out["knn_mse"] = knn_mse(embedding, truth.double() / truth_unit, k=KNN_NEIGHBOURS).item()
        return out

    return RepresentationDiagnostics(
        train=figures(train_embedding, train_truth),
        tracks={track: figures(*pair) for track, pair in tracks.items()},
    )


@torch.no_grad()
def encode(encoder: TensorDictModuleBase, observations: TensorDictBase) -> torch.Tensor:
    """(N, D) embeddings of ``observations``' N states (any batch shape, flattened row-major)."""
    flat = observations.select(*encoder.in_keys).reshape(-1)
    chunks = [encoder(part).get(encoder.out_keys[0]) for part in flat.split(_ENCODE_CHUNK)]
    return torch.cat(chunks)


def diagnose_rollouts(
    encoder: TensorDictModuleBase,
    training: TensorDictBase,
    rollouts: Mapping[str, TensorDictBase],
) -> RepresentationDiagnostics:
    """The figures of an evaluation.

    ``training``: training-track observations with their ``"state"`` (encoded here by
    ``encoder``); ``rollouts``: test track -> states with ``"state"`` and the embedding
    ``encoder`` wrote while acting (under ``encoder.out_keys[0]``, not recomputed).
    """
    embedding_key = encoder.out_keys[0]
    tracks = {
        track: (rollout.get(embedding_key).reshape(rollout.numel(), -1), ground_truth(rollout))
        for track, rollout in rollouts.items()
    }
    return diagnose(encode(encoder, training), ground_truth(training), tracks)


def replay_sample(replay_buffer: ReplayBuffer, size: int) -> TensorDictBase:
    """Up to ``size`` stored transitions evenly spaced over the buffer, without ``"next"``.

    Evenly spaced rather than drawn at random: the sample spans the buffer's history and the
    training run's random streams are left untouched (a diagnosed run collects exactly what an
    undiagnosed one would).
    """
    stored = len(replay_buffer)
    if stored == 0:
        raise ValueError("the replay buffer is empty: there is no training-track sample to probe")
    index = torch.linspace(0, stored - 1, min(size, stored)).round().long()
    sample = replay_buffer.storage[index]
    if STATE_KEY not in sample.keys():
        raise KeyError(
            f"the replay buffer stores no {STATE_KEY!r} (keys {sorted(map(str, sample.keys()))}): "
            "the diagnostics need the ground truth of the training-track states"
        )
    return sample.exclude("next")
