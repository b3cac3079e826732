import pytest
import torch

from torchrl_srl.diagnostics import LinearProbe, ground_truth_correlation, knn_mse

STATES, QUANTITIES, DIM = 2000, 7, 30


def gaussian(rows, cols, seed, scale=1.0, shift=0.0):
    generator = torch.Generator().manual_seed(seed)
    return torch.randn(rows, cols, generator=generator, dtype=torch.float64) * scale + shift


#: Quantities of very different units, as d_c (~1), speed (~20 m/s), curvature (~0.01 1/m).
UNITS = torch.logspace(-2, 2, QUANTITIES, dtype=torch.float64)


@pytest.fixture
def truth():
    return gaussian(STATES, QUANTITIES, seed=0) * UNITS


def test_probe_of_the_truth_itself_scores_r2_one_on_its_own_and_on_other_states(truth):
    probe = LinearProbe(truth, truth)
    other = gaussian(500, QUANTITIES, seed=1, scale=3.0, shift=5.0)  # another "track"
    assert probe.r2(truth, truth) == pytest.approx(torch.ones(QUANTITIES), abs=1e-4)
    assert probe.r2(other, other) == pytest.approx(torch.ones(QUANTITIES), abs=1e-4)


def test_probe_of_an_invertible_linear_map_of_the_truth_scores_r2_one(truth):
    # Mixed after scaling the units away: a map that squeezes a quantity into a direction of
    # relative variance 1e-8 would be under float32 resolution in a real embedding.
    mixing = gaussian(QUANTITIES, QUANTITIES, seed=2) + 3 * torch.eye(QUANTITIES)
    embedding = (truth / UNITS) @ mixing + 7.0
    probe = LinearProbe(embedding, truth)
    assert probe.r2(embedding, truth) == pytest.approx(torch.ones(QUANTITIES), abs=1e-3)


def test_probe_of_a_random_embedding_scores_r2_near_zero_on_fresh_states(truth):
    probe = LinearProbe(gaussian(STATES, DIM, seed=3), truth)
    r2 = probe.r2(gaussian(STATES, DIM, seed=4), gaussian(STATES, QUANTITIES, seed=5) * UNITS)
    assert r2.abs().max() < 0.05


def test_probe_predicting_the_states_mean_scores_r2_zero_exactly():
    values = torch.tensor([[0.0], [1.0], [2.0], [3.0]])
    probe = LinearProbe(values, values)
    # The embedding sits at the fitting mean, so the prediction is the fitting mean of the
    # quantity, 1.5, which is also the evaluated states' mean: SSE == SST.
    r2 = probe.r2(torch.full((4, 1), 1.5), torch.tensor([[0.0], [3.0], [0.0], [3.0]]))
    assert r2.item() == pytest.approx(0.0, abs=1e-12)


def test_probe_r2_is_nan_for_a_constant_quantity_and_a_constant_dimension_is_harmless(truth):
    embedding = torch.cat([truth, torch.full((STATES, 1), 4.0)], dim=1)
    probe = LinearProbe(embedding, truth)
    flat = truth.clone()
    flat[:, 2] = 0.5
    r2 = probe.r2(embedding, flat)
    assert torch.isnan(r2[2])
    assert r2[[0, 1, 3, 4, 5, 6]] == pytest.approx(torch.ones(6), abs=1e-4)


def test_gtc_is_one_when_each_quantity_is_an_affine_function_of_some_dimension(truth):
    permuted = truth[:, torch.randperm(QUANTITIES, generator=torch.Generator().manual_seed(6))]
    embedding = torch.cat([-3.0 * permuted + 2.0, gaussian(STATES, 5, seed=7)], dim=1)
    assert ground_truth_correlation(embedding, truth) == pytest.approx(
        torch.ones(QUANTITIES), abs=1e-9
    )


def test_gtc_of_a_random_embedding_is_near_zero(truth):
    gtc = ground_truth_correlation(gaussian(STATES, DIM, seed=8), truth)
    # The largest |corr| of 30 independent dimensions over 2000 states is ~0.07.
    assert gtc.max() < 0.15


def test_gtc_is_a_per_dimension_figure_that_a_linear_mixing_lowers(truth):
    standardised = truth / truth.std(0)
    rotation = torch.linalg.qr(gaussian(QUANTITIES, QUANTITIES, seed=9))[0]
    gtc = ground_truth_correlation(standardised @ rotation, truth)
    assert gtc.max() < 0.99  # the information is all there (probe R^2 = 1), spread over dims


def test_gtc_is_nan_for_a_constant_quantity_and_zero_for_a_constant_embedding(truth):
    flat = truth.clone()
    flat[:, 0] = -1.0
    gtc = ground_truth_correlation(truth, flat)
    assert torch.isnan(gtc[0]) and gtc[1:] == pytest.approx(torch.ones(6), abs=1e-9)
    constant = ground_truth_correlation(torch.ones(STATES, DIM), truth)
    assert torch.equal(constant, torch.zeros(QUANTITIES, dtype=torch.float64))


def test_knn_mse_on_a_hand_computed_case():
    embedding = torch.tensor([[0.0], [1.0], [10.0], [11.0]])
    truth = torch.tensor([[0.0], [5.0], [1.0], [3.0]])
    # k=1: 0<->1 and 10<->11 are each other's neighbours: (5^2 + 5^2 + 2^2 + 2^2) / 4.
    assert knn_mse(embedding, truth, k=1).item() == pytest.approx(14.5)
    # k=2 adds each state's second neighbour: 0->10, 1->10, 10->1, 11->1.
    second = ((0 - 1) ** 2 + (5 - 1) ** 2 + (1 - 5) ** 2 + (3 - 5) ** 2) / 4
    assert knn_mse(embedding, truth, k=2).item() == pytest.approx((14.5 + second) / 2)


def test_knn_mse_of_the_truth_is_far_below_a_random_embedding_s(truth):
    standardised = truth / truth.std(0)
    of_truth = knn_mse(standardised, standardised).item()
    of_random = knn_mse(gaussian(STATES, DIM, seed=10), standardised).item()
    # Unrelated neighbours are two independent draws: E|t_i - t_j|^2 = 2 per unit quantity.
    assert of_random == pytest.approx(2 * QUANTITIES, rel=0.1)
    # The truth's own neighbours: the 5 nearest of 2000 states in 7 dimensions, ~0.5 apart
    # per quantity.
    assert of_truth < 0.2 * of_random


def test_knn_mse_does_not_depend_on_the_chunk_size(truth):
    embedding = gaussian(STATES, DIM, seed=11)
    whole = knn_mse(embedding, truth, chunk=STATES)
    assert knn_mse(embedding, truth, chunk=333).item() == pytest.approx(whole.item(), rel=1e-12)


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda: knn_mse(torch.ones(5, 2), torch.ones(4, 1)), "5 states but truth has 4"),
        (lambda: knn_mse(torch.rand(5, 2), torch.rand(5, 1), k=5), r"k must be an int in \[1, 4\]"),
        (lambda: knn_mse(torch.rand(5), torch.rand(5, 1)), r"\(N, D\)"),
        (lambda: LinearProbe(torch.rand(5, 2), torch.rand(5, 1), ridge=0.0), "ridge must be > 0"),
        (lambda: ground_truth_correlation(torch.rand(1, 2), torch.rand(1, 1)), "at least 2"),
    ],
)
def test_bad_inputs_are_refused_naming_the_value(call, named):
    with pytest.raises(ValueError, match=named):
        call()


def test_probe_r2_measures_the_scored_states_variance_about_their_own_mean():
    # Constant embedding: the probe predicts the fitting states' mean truth, 0.
    probe = LinearProbe(torch.zeros(4, 1), torch.tensor([[-1.0], [1.0], [-1.0], [1.0]]))
    # Scored states with mean 3: SSE = 2^2 + 4^2 = 20, SST about their own mean = 2, so
    # R^2 = 1 - 20 / 2 = -9 (about the fitting states' mean it would read 1 - 20 / 20 = 0).
    r2 = probe.r2(torch.zeros(2, 1), torch.tensor([[2.0], [4.0]]))
    assert r2.item() == pytest.approx(-9.0)
