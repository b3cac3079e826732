"""Dynamic loss scaling: the paper's c_i rule (§III-A) kept while learning."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.objectives import LossModule

from tests.methods.agents import make_updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import DynamicLossScaling, SRLLoss


class Scaled(LossModule):
    """A term whose embedding gradient has a known 2-norm: ``scale`` times the sum of the
    embedding, so |dL/ds| = scale * sqrt(number of embedding entries)."""

    def __init__(self, scale: float):
        super().__init__()
        self.scale = scale

    def forward(self, td):
        return TensorDict({"loss": self.scale * td["embedding"].sum()}, [])


def _batch(seed):
    from torchrl_srl.envs.specs import random_transitions

    return random_transitions(16, ("track", "car"), seed=seed)


def test_two_terms_whose_norms_differ_threefold_end_with_c_i_in_that_ratio():
    model = make_srl_model(("track", "car"))
    loss = SRLLoss(model.transition_encoder, {"small": Scaled(1.0), "large": Scaled(3.0)})
    scaling = DynamicLossScaling(loss, refresh_every=1, horizon=4)
    for seed in range(6):
        scaling.observe(_batch(seed))
    coefs = loss.coefs()
    assert coefs["small"] / coefs["large"] == pytest.approx(3.0)
    # Without an RL term the reference is the median norm: the two weighted norms are equal.
    assert coefs["small"] * scaling.averages["small"] == pytest.approx(
        coefs["large"] * scaling.averages["large"]
    )


def test_the_averages_follow_a_norm_that_changes_and_only_every_refresh():
    model = make_srl_model(("track", "car"))
    term = Scaled(1.0)
    loss = SRLLoss(model.transition_encoder, {"moving": term, "fixed": Scaled(1.0)})
    scaling = DynamicLossScaling(loss, refresh_every=2, horizon=4)
    assert scaling.observe(_batch(0)) is None  # not yet a refresh
    assert scaling.observe(_batch(1)) is not None
    first = scaling.averages["moving"]
    term.scale = 5.0
    scaling.observe(_batch(2))
    scaling.observe(_batch(3))
    # One measurement at 5x, weighed refresh_every / horizon = 1/2: halfway to it.
    assert scaling.averages["moving"] == pytest.approx(first * (0.5 + 0.5 * 5.0))
    assert loss.coefs()["moving"] < loss.coefs()["fixed"]


def test_an_updater_with_dynamic_scaling_sets_every_composition_and_logs_the_c_i(replay):
    torch.manual_seed(0)
    updater = make_updater("alt", alt_phase_updates=4)
    updater.scale_dynamically(refresh_every=2, horizon=4)
    metrics = updater.run(replay, num_updates=8, batch_size=16)  # 8 SRL-phase updates count
    assert updater.dynamic.updates == 8
    coefs = updater.sim_loss.coefs()
    assert updater.srl_phase_loss.coefs() == coefs
    assert metrics["coef_slowness"] > 0  # the refreshed c_i reach the logged metrics
    state = updater.state_dict()
    assert state["dynamic"]["updates"] == 8


def test_fixed_c_i_neither_measure_nor_save_a_dynamic_state(replay):
    torch.manual_seed(0)
    updater = make_updater("sim")
    before = updater.sim_loss.coefs()
    metrics = updater.run(replay, num_updates=4, batch_size=16)
    assert updater.sim_loss.coefs() == before
    assert "dynamic" not in updater.state_dict()
    assert not any(key.startswith("coef_") for key in metrics)


def test_a_dynamic_run_refuses_a_checkpoint_made_with_fixed_c_i():
    fixed = make_updater("sim")
    dynamic = make_updater("sim")
    dynamic.scale_dynamically(refresh_every=2, horizon=4)
    with pytest.raises(ValueError, match="holds no dynamic scaling"):
        dynamic.load_state_dict(fixed.state_dict())


def test_bad_settings_are_named():
    loss = SRLLoss(make_srl_model(("track", "car")).transition_encoder, {"a": Scaled(1.0)})
    with pytest.raises(ValueError, match="refresh_every must be an int >= 1"):
        DynamicLossScaling(loss, refresh_every=0)
    with pytest.raises(ValueError, match=r"horizon \(5\) must be >= refresh_every \(10\)"):
        DynamicLossScaling(loss, refresh_every=10, horizon=5)
