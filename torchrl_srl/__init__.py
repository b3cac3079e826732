"""torchrl-srl: state representation learning integrated into deep RL, on TorchRL.

Reference implementation of de Bruin, Kober, Tuyls and Babuška, "Integrating State Representation
Learning into Deep Reinforcement Learning", RA-L 2018.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    # pyproject.toml is the single source of the version; the installed metadata carries it.
    __version__ = version("torchrl-srl")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
