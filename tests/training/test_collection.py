"""EpisodeCollector yields what TorchRL's Collector yields in the training loop's set-up: the
same whole-episode chunks (every entry the replay buffer stores, bitwise), from the same draws
of the global RNG and the env's generator."""

import pytest
import torch
from torchrl.collectors import Collector

from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.agent import run_env_kwargs
from torchrl_srl.training.collection import EpisodeCollector, make_collector, torchrl_collector
from torchrl_srl.training.factory import make_env, make_exploration_policy
from torchrl_srl.training.run import POLICY_OUTPUTS


def _setup(load, modalities, num_envs=1, *overrides):
    cfg = load("rl_torcs", "env.max_episode_steps=40", *overrides)
    torch.manual_seed(3)
    env = make_env(
        track=cfg.env.train_track,
        num_envs=num_envs,
        modalities=modalities,
        seed=3,
        **run_env_kwargs(cfg),
    )
    model = make_srl_model(modalities)
    return env, make_exploration_policy(model.q_network, env.action_spec, 0.3)


def _chunks(collector, count):
    chunks, states = [], []
    for chunk in collector:
        chunks.append(chunk.exclude(*POLICY_OUTPUTS))
        states.append(torch.get_rng_state())
        if len(chunks) == count:
            return chunks, states
    raise AssertionError("the collector stopped")


@pytest.mark.parametrize(
    ("modalities", "overrides"),
    [
        (("track", "car"), ()),
        (("pixels", "track", "car"), ()),
        # One TorcsEnv: batch size (), not the stand-in's (1,).
        pytest.param(("track", "car"), ("tracks=torcs",), marks=pytest.mark.torcs, id="torcs"),
    ],
)
def test_episode_chunks_and_rng_draws_are_the_collectors(smoke_config, modalities, overrides):
    runs = {}
    for name in ("torchrl", "lean"):
        env, policy = _setup(smoke_config, modalities, 1, *overrides)
        if name == "torchrl":
            # 50 random steps: they end within an episode.
            collector = torchrl_collector(env, policy, init_random_frames=50, device="cpu")
        else:
            collector = EpisodeCollector(env, policy, init_random_frames=50)
        after_setup = torch.get_rng_state()
        chunks, states = _chunks(collector, 5)
        generator = getattr(env, "episode_generator", None)  # the stand-in's
        runs[name] = (after_setup, chunks, states, generator and generator.get_state())
        collector.shutdown()
    (setup_a, chunks_a, states_a, gen_a), (setup_b, chunks_b, states_b, gen_b) = runs.values()
    assert torch.equal(setup_a, setup_b)
    assert [c.batch_size for c in chunks_a] == [c.batch_size for c in chunks_b]
    for a, b in zip(chunks_a, chunks_b, strict=True):
        assert set(a.keys(True, True)) == set(b.keys(True, True))
        for key in a.keys(True, True):
            assert a.get(key).dtype == b.get(key).dtype, key
            assert torch.equal(a.get(key), b.get(key)), key
    assert all(torch.equal(a, b) for a, b in zip(states_a, states_b, strict=True))
    assert gen_a is gen_b is None or torch.equal(gen_a, gen_b)


def test_several_cars_keep_torchrls_collector(smoke_config):
    env, policy = _setup(smoke_config, ("track", "car"), num_envs=2)
    collector = make_collector(env, policy, init_random_frames=0, device="cpu")
    assert isinstance(collector, Collector)
    collector.shutdown()
    with pytest.raises(ValueError, match=r"env.batch_size must be \(1,\) or \(\), got \(2,\)"):
        EpisodeCollector(make_env(**_env_kwargs(smoke_config, 2)), policy)


def _env_kwargs(load, num_envs):
    cfg = load("rl_torcs")
    return dict(
        track=cfg.env.train_track,
        num_envs=num_envs,
        modalities=("track", "car"),
        **run_env_kwargs(cfg),
    )
