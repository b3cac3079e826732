"""A phase moves only the parameters its losses reach (docs/design.md, invariant 6).

Adam keeps stepping a parameter on its first moment while its gradient is a tensor of zeros; only
a gradient of ``None`` makes it skip the parameter. So a term weighted 0 must be left out of the
graph, not multiplied by 0.
"""

from collections import defaultdict

import torch

from tests.methods.agents import make_updater


def _state(updater, prefix: str) -> dict[str, torch.Tensor]:
    return {
        name: p.detach().clone()
        for name, p in updater.model.named_parameters()
        if name.startswith(prefix)
    }


def test_an_srl_phase_of_alt_without_qfix_leaves_the_q_head_bitwise_unchanged(replay):
    torch.manual_seed(0)
    updater = make_updater("alt", qfix_coef=0.0, alt_phase_updates=8)
    updater.run(replay, num_updates=16, batch_size=16)  # two SRL and two RL phases of 8
    # Adam has a first moment for the Q head now (from the RL phases).
    assert any(updater.optimizer.state[p] for p in updater.model.q_head.parameters())
    q_head = _state(updater, "q_head.")
    encoder = _state(updater, "encoder.")
    metrics = defaultdict(list)
    updater.srl_phase(replay.sample(8 * 16), 16, metrics)
    for name, value in _state(updater, "q_head.").items():
        assert torch.equal(value, q_head[name]), name
    # ... while the phase did train the representation, and no Q-fix term was weighed.
    assert any(not torch.equal(v, encoder[k]) for k, v in _state(updater, "encoder.").items())
    assert "loss_qfix" not in metrics


def test_an_srl_phase_with_qfix_moves_the_q_head(replay):
    torch.manual_seed(0)
    updater = make_updater("alt", qfix_coef=0.5, alt_phase_updates=8)
    updater.run(replay, num_updates=16, batch_size=16)
    q_head = _state(updater, "q_head.")
    updater.srl_phase(replay.sample(8 * 16), 16, defaultdict(list))
    assert any(not torch.equal(v, q_head[k]) for k, v in _state(updater, "q_head.").items())


def test_a_term_weighted_zero_leaves_its_head_unchanged_and_is_still_measured(replay):
    torch.manual_seed(0)
    updater = make_updater("sim")
    updater.run(replay, num_updates=4, batch_size=16)  # the reward head has momentum now
    updater.set_coefs({"reward_prediction": 0.0})
    reward_head = _state(updater, "reward_head.")
    metrics = defaultdict(list)
    updater.step(updater.sim_loss, replay.sample(16), metrics)
    for name, value in _state(updater, "reward_head.").items():
        assert torch.equal(value, reward_head[name]), name
    assert "loss_reward_prediction" not in metrics
    assert metrics["raw_reward_prediction"][0] > 0  # the unweighted value is still logged
