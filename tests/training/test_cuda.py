"""``device=cuda`` end to end: the stand-in, replay, acting and updates on the GPU. Skipped
where CUDA is absent."""

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.envs.specs import make_observation_spec
from torchrl_srl.methods.updater import Updater
from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import PAPER_TERMS
from torchrl_srl.training.loop import train

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")


@pytest.mark.parametrize("recipe", ["rl_torcs", "alt_torcs"])
def test_a_smoke_run_on_cuda_trains_and_evaluates_on_the_device(recipe, smoke_config, tmp_path):
    cfg = smoke_config(recipe, "device=cuda")
    result = train(cfg, run_dir=tmp_path)
    assert result["env_steps"] == cfg.total_steps
    assert result["num_updates"] > 0
    assert (tmp_path / "eval.jsonl").read_text().strip()
    state = torch.load(tmp_path / "model.pt")
    assert all(value.is_cuda for value in state.values())


@pytest.mark.parametrize("method", ["rl", "sim", "alt"])
def test_updates_on_cuda_match_the_same_updates_on_cpu(method):
    torch.manual_seed(0)
    spec = make_observation_spec((64,), state=False)
    data = spec.rand()
    data["next"] = spec.rand()
    data["action"] = torch.randint(0, 6, (64,))
    data["next", "reward"] = torch.randn(64, 1)
    data["next", "done"] = data["next", "terminated"] = torch.zeros(64, 1, dtype=torch.bool)
    models, params = {}, {}
    for device in ("cpu", "cuda"):
        torch.manual_seed(1)
        models[device] = make_srl_model().to(device)
        terms = PAPER_TERMS if method != "rl" else ()
        updater = Updater(models[device], method, terms=terms, alt_phase_updates=4)
        buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(64, device=device))
        buffer.extend(data.to(device))
        torch.manual_seed(2)  # the same replay draws on both devices
        updater.run(buffer, 4, 16)
        params[device] = {k: v.cpu() for k, v in models[device].state_dict().items()}
    for name, value in params["cpu"].items():
        torch.testing.assert_close(params["cuda"][name], value, rtol=1e-3, atol=1e-4, msg=name)
