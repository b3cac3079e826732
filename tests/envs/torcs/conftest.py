"""TORCS-marked tests need the real simulator and the bridge robot.

Where they are missing the tests skip and say how to install them, except under CI (the ``CI``
environment variable set): there a missing TORCS fails the run, so that CI cannot pass without
having driven the real simulator.
"""

import os

import pytest

from torchrl_srl.envs.torcs.paths import TorcsNotInstalledError, load_install


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("torcs") is None:
        return
    try:
        load_install()
    except TorcsNotInstalledError as err:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set, so the real TORCS must be installed: {err}", pytrace=False)
        pytest.skip(str(err))
