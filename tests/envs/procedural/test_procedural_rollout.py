"""ProceduralRacingEnv.rollout (CompleteStepMixin's recording loop) gives TorchRL's rollout."""

import pytest
import torch
from torchrl.envs import EnvBase

from torchrl_srl.envs import ProceduralRacingEnv


@pytest.mark.parametrize("pixels", [False, True])
@pytest.mark.parametrize("break_when_any_done", [False, True])
def test_rollout_is_torchrls_with_partial_resets(pixels, break_when_any_done):
    env = ProceduralRacingEnv("track1", batch_size=4, pixels=pixels)
    results = []
    for rollout in (EnvBase.rollout, type(env).rollout):
        env.set_seed(0)
        torch.manual_seed(0)  # random actions
        results.append(rollout(env, 120, break_when_any_done=break_when_any_done))
    expected, result = results
    assert result.shape == expected.shape
    if not break_when_any_done:  # random driving: some cars finish and restart
        assert result["next", "done"].any()
    assert list(result.keys(True, True)) == list(expected.keys(True, True))
    assert (result == expected).all()
