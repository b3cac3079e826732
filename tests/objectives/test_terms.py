"""Each SRL term against a value computed by hand on a tiny input."""

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule

from torchrl_srl.modules import AffineHead
from torchrl_srl.objectives import (
    AutoEncodingLoss,
    DiversityLoss,
    ForwardDynamicsLoss,
    InverseDynamicsLoss,
    RewardPredictionLoss,
    SlownessLoss,
)


def embeddings(root, following, **extra):
    root, following = torch.tensor(root), torch.tensor(following)
    td = TensorDict({"embedding": root, ("next", "embedding"): following}, [root.shape[0]])
    td.update({k: v for k, v in extra.items()})
    return td


def constant_head(in_features, out_shape, bias, one_hot_inputs=(), in_keys=(), out_key="y"):
    head = AffineHead(in_features, out_shape, one_hot_inputs=one_hot_inputs)
    with torch.no_grad():
        head.weight.zero_()
        head.bias.copy_(torch.as_tensor(bias, dtype=torch.float32).flatten())
    return TensorDictModule(head, in_keys=list(in_keys), out_keys=[out_key])


def test_slowness_is_the_mean_squared_distance_of_consecutive_embeddings():
    td = embeddings([[0.0, 0.0], [1.0, 1.0]], [[1.0, 0.0], [1.0, 3.0]])
    assert SlownessLoss()(td)["loss_slowness"].item() == pytest.approx((1 + 4) / 2)
    assert SlownessLoss(reduction="sum")(td)["loss_slowness"].item() == pytest.approx(5)
    per_sample = SlownessLoss(reduction="none")(td)["loss_slowness"]
    assert per_sample.tolist() == [1.0, 4.0]


def test_diversity_averages_exp_minus_distance_over_non_consecutive_pairs():
    # indices 0, 5, 6, 5: the pairs (5, 6) and (6, 5) are consecutive, (5, 5) identical.
    root = [[0.0, 0.0], [3.0, 4.0], [0.0, 1.0], [6.0, 8.0]]
    td = embeddings(root, root, index=torch.tensor([0, 5, 6, 5]))
    kept = [(0, 1), (0, 2), (0, 3)]
    points = torch.tensor(root)
    expected = sum(math.exp(-(points[i] - points[j]).norm().item()) for i, j in kept) / 3
    assert expected == pytest.approx((math.exp(-5) + math.exp(-1) + math.exp(-10)) / 3)
    assert DiversityLoss()(td)["loss_diversity"].item() == pytest.approx(expected)
    all_pairs = [(i, j) for i in range(4) for j in range(i + 1, 4)]
    expected_all = sum(math.exp(-(points[i] - points[j]).norm().item()) for i, j in all_pairs) / 6
    unmasked = DiversityLoss(exclude_consecutive=False)(td.exclude("index"))
    assert unmasked["loss_diversity"].item() == pytest.approx(expected_all)


def test_diversity_gradient_is_finite_with_repeated_embeddings():
    root = torch.zeros(3, 2, requires_grad=True)
    td = TensorDict({"embedding": root, "index": torch.tensor([0, 0, 10])}, [3])
    DiversityLoss()(td)["loss_diversity"].backward()
    assert torch.isfinite(root.grad).all()


def test_inverse_dynamics_is_the_cross_entropy_of_the_taken_action():
    head = AffineHead([2, 2], 3)
    with torch.no_grad():
        head.weight.copy_(torch.tensor([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 1]]))
        head.bias.zero_()
    module = TensorDictModule(
        head, in_keys=["embedding", ("next", "embedding")], out_keys=["logits"]
    )
    td = embeddings([[1.0, 2.0]], [[0.5, 0.5]], action=torch.tensor([2]))
    logits = torch.tensor([1.0, 2.0, 1.0])
    expected = -(logits[2] - torch.logsumexp(logits, 0)).item()
    assert InverseDynamicsLoss(module)(td)["loss_inverse_dynamics"].item() == pytest.approx(
        expected
    )
    td["action"] = torch.tensor([[0, 0, 1]])  # one-hot gives the same value
    assert InverseDynamicsLoss(module)(td)["loss_inverse_dynamics"].item() == pytest.approx(
        expected
    )


def test_forward_dynamics_is_the_squared_error_to_the_next_embedding():
    head = constant_head(
        [2, 3], 2, [1.0, -1.0], one_hot_inputs=[1], in_keys=["embedding", "action"]
    )
    td = embeddings([[9.0, 9.0]], [[0.0, 1.0]], action=torch.tensor([1]))
    # (1 - 0)^2 + (-1 - 1)^2
    assert ForwardDynamicsLoss(head)(td)["loss_forward_dynamics"].item() == pytest.approx(5.0)


def test_reward_prediction_is_the_squared_error_to_the_next_reward():
    head = constant_head(
        [2, 3, 2],
        1,
        [0.5],
        one_hot_inputs=[1],
        in_keys=["embedding", "action", ("next", "embedding")],
    )
    td = embeddings(
        [[0.0, 0.0], [1.0, 1.0]],
        [[0.0, 0.0], [1.0, 1.0]],
        action=torch.tensor([0, 2]),
    )
    td["next", "reward"] = torch.tensor([[1.5], [0.0]])
    loss = RewardPredictionLoss(head)(td)["loss_reward_prediction"]
    assert loss.item() == pytest.approx((1.0 + 0.25) / 2)


def test_autoencoding_track_reconstructs_the_normalised_range_finders():
    head = constant_head([2], 19, torch.zeros(19), in_keys=["embedding"])
    track = torch.full((1, 19), 100.0)
    track[0, 0] = -1.0  # off-track reading stays -1
    td = embeddings([[0.0, 0.0]], [[0.0, 0.0]], track=track)
    loss = AutoEncodingLoss(head, modality="track")(td)["loss_autoencoding"]
    assert loss.item() == pytest.approx(1.0 + 18 * 0.5**2)


def test_autoencoding_pixels_reconstructs_the_downsampled_image():
    head = constant_head([2], (3, 32, 32), torch.full((3 * 32 * 32,), 0.5), in_keys=["embedding"])
    pixels = torch.full((1, 3, 64, 64), 255, dtype=torch.uint8)
    td = embeddings([[0.0, 0.0]], [[0.0, 0.0]], pixels=pixels)
    loss = AutoEncodingLoss(head, modality="pixels")(td)["loss_autoencoding"]
    assert loss.item() == pytest.approx(3 * 32 * 32 * 0.25)
