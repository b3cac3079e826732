import pytest

from torchrl_srl.envs import TorcsEnv

TRACK = "g-track-1"  # 2.06 km: a lap is ~1070 steps, well under a second of wall time


@pytest.fixture
def torcs_envs():
    """``make(**kwargs)`` builds a TorcsEnv on TRACK (or ``track=``); all are closed afterwards."""
    envs = []

    def make(**kwargs):
        env = TorcsEnv(kwargs.pop("track", TRACK), **kwargs)
        envs.append(env)
        return env

    yield make
    for env in envs:
        if not env.is_closed:
            env.close()
