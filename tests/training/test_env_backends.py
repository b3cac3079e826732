import pytest

from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.training.factory import ENV_BACKENDS, make_env


def test_a_registered_backend_is_built_by_name_with_the_runs_settings(monkeypatch):
    monkeypatch.setattr(ENV_BACKENDS, "_entries", dict(ENV_BACKENDS._entries))
    seen = {}

    def make_recorded_env(track, settings):
        seen.update(track=track, settings=settings)
        return ProceduralRacingEnv(track, batch_size=settings.num_envs, pixels=settings.pixels)

    ENV_BACKENDS.register("recorded", make_recorded_env)
    env = make_env(
        "recorded",
        "track2",
        num_envs=3,
        modalities=("track", "car"),
        frame_skip=5,
        rules=TerminationRules(),
        seed=0,
    )
    assert env.batch_size == (3,)
    assert seen["track"] == "track2"
    assert seen["settings"].pixels is False and seen["settings"].frame_skip == 5


def test_unknown_backend_is_an_error_listing_the_registered_ones():
    with pytest.raises(ValueError, match=r"unknown env backend 'carla'.*'procedural', 'torcs'"):
        make_env("carla", "track1", frame_skip=5, rules=TerminationRules())
