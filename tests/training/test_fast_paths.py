"""``torchrl_fast_paths``: our replacements of TorchRL pieces (the env's step and rollout,
EpisodeCollector, DoubleDQNLoss, the direct replay sampler) and TorchRL's own
(``EnvBase.step``/``rollout``, ``Collector``, ``DQNLoss(double_dqn=True)``,
``ReplayBuffer.sample``) give a fixed-seed run the same records and
bitwise the same final parameters."""

import pytest
import torch
from omegaconf import OmegaConf
from torchrl.collectors import Collector
from torchrl.envs import EnvBase
from torchrl.objectives import DQNLoss

from tests.training.spies import run_records
from torchrl_srl.objectives import DoubleDQNLoss
from torchrl_srl.training import agent, run
from torchrl_srl.training.collection import EpisodeCollector
from torchrl_srl.training.loop import train

#: Long enough for target updates and an evaluation; vector observations (the pixel encoder's
#: maths are the same on both settings, only slower).
SHORT_RUN = ("total_steps=300", "eval.interval_steps=200", "env.modalities=[track,car]")


@pytest.mark.parametrize(
    ("method", "setting"),
    [
        pytest.param("rl_torcs", (), id="rl"),
        pytest.param("sim_torcs", (), id="sim"),
        pytest.param("alt_torcs", (), id="alt"),
        # TorcsEnv (batch size ()): its own step, TorchRL's Collector on one env of no batch.
        pytest.param("rl_torcs", ("tracks=torcs",), marks=pytest.mark.torcs, id="rl-torcs"),
    ],
)
def test_the_stock_torchrl_pieces_give_bitwise_the_fast_paths_records(
    smoke_config, tmp_path, monkeypatch, method, setting
):
    built = []
    for module, name in ((run, "make_env"), (run, "make_collector"), (agent, "make_updater")):
        original = getattr(module, name)

        def spy(*args, _original=original, **kwargs):
            made = _original(*args, **kwargs)
            built.append(made)
            return made

        monkeypatch.setattr(module, name, spy)
    for fast in (True, False):
        cfg = smoke_config(method, *SHORT_RUN, *setting, f"torchrl_fast_paths={str(fast).lower()}")
        train(cfg, run_dir=tmp_path / str(fast))
    envs = [made for made in built if isinstance(made, EnvBase)]  # training's, then evaluation's
    assert all(env.torchrl_fast_paths for env in envs[: len(envs) // 2])
    assert not any(env.torchrl_fast_paths for env in envs[len(envs) // 2 :])
    fast_updater, fast_collector, stock_updater, stock_collector = (
        made for made in built if not isinstance(made, EnvBase)
    )
    assert type(fast_collector) is EpisodeCollector and type(stock_collector) is Collector
    assert type(fast_updater.dqn) is DoubleDQNLoss and type(stock_updater.dqn) is DQNLoss
    assert fast_updater.torchrl_fast_paths and not stock_updater.torchrl_fast_paths
    assert OmegaConf.load(tmp_path / "False" / "config.yaml").torchrl_fast_paths is False
    assert run_records(tmp_path / "True") == run_records(tmp_path / "False")
    fast, stock = (torch.load(tmp_path / name / "model.pt") for name in ("True", "False"))
    assert fast.keys() == stock.keys()
    assert all(torch.equal(fast[name], stock[name]) for name in stock)
    assert len(run_records(tmp_path / "True")[1]) >= 1  # an evaluation ran
