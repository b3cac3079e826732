from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

CONFIG_DIR = Path(__file__).resolve().parents[2] / "recipes" / "config"


def load_config(recipe: str, *overrides: str):
    """A recipe's config as Hydra composes it for ``python recipes/<recipe>.py <overrides>``."""
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        return compose(config_name=recipe, overrides=list(overrides))


@pytest.fixture
def smoke_config():
    def make(recipe: str, *overrides: str):
        return load_config(recipe, "budget=smoke", "logger.progress_bar=false", *overrides)

    return make
