import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.diagnostics.schema import FIGURES as FIGURES_IN_ORDER
from tests.diagnostics.schema import QUANTITIES as SCHEMA_QUANTITIES
from tests.diagnostics.schema import RECORD
from torchrl_srl.diagnostics import (
    KNN_NEIGHBOURS,
    QUANTITIES,
    diagnose,
    diagnose_rollouts,
    encode,
    ground_truth,
    replay_sample,
)
from torchrl_srl.envs.constants import STATE_KEY
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.evaluation import Evaluator
from torchrl_srl.training.factory import make_env

VECTOR = ("track", "car")
FIGURES = set(FIGURES_IN_ORDER)


def make_track_env(track):
    rules = TerminationRules(grace_period_s=5.0, stop_speed_mps=0.5, max_episode_steps=2000)
    return make_env("procedural", track, modalities=VECTOR, frame_skip=5, rules=rules, seed=0)


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return make_srl_model(VECTOR)


@pytest.fixture(scope="module")
def evaluator(model):
    evaluator = Evaluator(model, make_track_env, ["track2"], steps=120, epsilon=1.0)
    yield evaluator
    evaluator.close()


@pytest.fixture(scope="module")
def rollout(evaluator):
    """120 steps of random driving on track2: the states vary in every quantity."""
    return evaluator.rollout(evaluator.envs["track2"])


def test_ground_truth_columns_are_the_state_entries_in_quantity_order(rollout):
    truth = ground_truth(rollout)
    state = rollout[STATE_KEY].reshape(-1)
    assert truth.shape == (120, len(QUANTITIES))
    assert QUANTITIES == SCHEMA_QUANTITIES
    expected = torch.cat(
        [state[name] for name in ("track_pos", "angle", "speed_mps", "distance_m")]
        + [state["curvature_ahead"]],
        dim=1,
    )
    assert torch.equal(truth, expected.double())


def test_ground_truth_without_state_names_what_is_missing(rollout):
    with pytest.raises(KeyError, match="'state', 'track_pos'"):
        ground_truth(rollout.exclude(STATE_KEY))


def test_encode_in_chunks_gives_the_encoder_s_embedding_of_every_state(model, rollout):
    observations = torch.cat([rollout] * 3, dim=1)  # 360 states: more than one chunk
    with torch.no_grad():
        whole = model.encoder(observations.reshape(-1).select(*model.encoder.in_keys))
    assert torch.allclose(encode(model.encoder, observations), whole["embedding"], atol=1e-6)


def test_diagnose_writes_every_figure_per_track_and_the_training_ones_in_each_record(rollout):
    truth = ground_truth(rollout)
    noise = torch.randn(truth.shape[0], 5, generator=torch.Generator().manual_seed(0))
    embedding = torch.cat([truth, noise.double()], dim=1)  # the truth itself, plus junk dims
    result = diagnose(embedding, truth, {"track2": (embedding, truth)})
    assert set(result.train) == FIGURES and set(result.tracks["track2"]) == FIGURES
    varies = truth.std(0) > 0
    assert varies.sum() >= 4  # the start straight's curvature may be constant
    for q, varying in zip(QUANTITIES, varies.tolist(), strict=True):
        figures = result.tracks["track2"]
        if varying:
            assert figures[f"probe_r2/{q}"] == pytest.approx(1.0, abs=1e-6)
            assert figures[f"gtc/{q}"] == pytest.approx(1.0, abs=1e-9)
        else:
            assert math.isnan(figures[f"probe_r2/{q}"]) and math.isnan(figures[f"gtc/{q}"])
    record = result.record("track2")
    assert set(record) == RECORD
    assert all(isinstance(value, float) for value in record.values())
    scalars = result.scalars("track1")
    assert scalars["eval/track1/knn_mse"] == result.train["knn_mse"]
    assert scalars["eval/track2/probe_r2/speed_mps"] == record["probe_r2/speed_mps"]


def test_knn_mse_is_in_units_of_the_training_track_spread(rollout):
    truth = ground_truth(rollout)
    embedding = torch.randn(truth.shape[0], 8, generator=torch.Generator().manual_seed(1))
    once = diagnose(embedding, truth, {"t": (embedding, truth)})
    # Scaling a quantity on every track alike (a change of unit) changes no KNN-MSE.
    scaled = truth * torch.logspace(-3, 3, len(QUANTITIES), dtype=torch.float64)
    twice = diagnose(embedding, scaled, {"t": (embedding, scaled)})
    assert twice.tracks["t"]["knn_mse"] == pytest.approx(once.tracks["t"]["knn_mse"], rel=1e-9)


def test_diagnose_refuses_truth_without_one_column_per_quantity():
    with pytest.raises(ValueError, match="one per quantity"):
        diagnose(torch.rand(10, 3), torch.rand(10, 2), {})


def test_rollout_diagnostics_use_the_embedding_written_while_acting(model, rollout):
    # The rollout's own embedding, zeroed: were it recomputed, the GTC would not be 0.
    acted = rollout.select("embedding", STATE_KEY).clone()
    acted["embedding"].zero_()
    result = diagnose_rollouts(model.encoder, rollout, {"track2": acted})
    gtc = [result.tracks["track2"][f"gtc/{q}"] for q in QUANTITIES]
    assert all(value == 0.0 or math.isnan(value) for value in gtc)  # NaN: a constant quantity
    assert result.train["gtc/speed_mps"] > 0  # the training sample is encoded


def test_evaluation_carries_the_diagnostics_of_its_rollouts(model, rollout):
    evaluator = Evaluator(
        model, make_track_env, ["track2", "track3"], steps=30, training_sample=lambda: rollout
    )
    try:
        evaluation = evaluator(None, model)
    finally:
        evaluator.close()
    assert set(evaluation.mean_reward) == {"track2", "track3"}
    assert set(evaluation.diagnostics.tracks) == {"track2", "track3"}
    assert set(evaluation.diagnostics.record("track3")) == RECORD


def test_evaluation_without_training_sample_has_no_diagnostics(evaluator, model):
    evaluation = evaluator(None, model)
    assert evaluation.diagnostics.record("track2") == {}
    assert evaluation.diagnostics.scalars("track1") == {}


def test_diagnostics_need_more_eval_steps_than_neighbours(model):
    with pytest.raises(ValueError, match=f"eval steps \\({KNN_NEIGHBOURS}\\)"):
        Evaluator(model, make_track_env, [], steps=KNN_NEIGHBOURS, training_sample=dict)


def test_replay_sample_spans_the_buffer_evenly_without_next():
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(100))
    buffer.extend(
        TensorDict(
            {
                "track": torch.arange(50.0)[:, None],
                STATE_KEY: {"track_pos": torch.zeros(50, 1)},
                "next": {"track": torch.zeros(50, 1)},
            },
            batch_size=[50],
        )
    )
    sample = replay_sample(buffer, 6)
    assert sample["track"].squeeze(1).tolist() == [0.0, 10.0, 20.0, 29.0, 39.0, 49.0]
    assert "next" not in sample.keys()
    assert replay_sample(buffer, 500).shape == (50,)


def test_replay_sample_refuses_a_buffer_without_ground_truth():
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(10))
    with pytest.raises(ValueError, match="empty"):
        replay_sample(buffer, 5)
    buffer.extend(TensorDict({"track": torch.zeros(4, 1)}, batch_size=[4]))
    with pytest.raises(KeyError, match="stores no 'state'"):
        replay_sample(buffer, 5)
