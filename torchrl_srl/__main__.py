"""``python -m torchrl_srl``: report the installed versions and which backends are usable."""

from __future__ import annotations

import importlib.metadata
import platform

import torchrl_srl


def main() -> None:
    print(f"torchrl-srl {torchrl_srl.__version__} on Python {platform.python_version()}")
    for dist in ("torch", "torchrl", "tensordict", "gymnasium"):
        try:
            print(f"  {dist:<11} {importlib.metadata.version(dist)}")
        except importlib.metadata.PackageNotFoundError:
            print(f"  {dist:<11} not installed")


if __name__ == "__main__":
    main()
