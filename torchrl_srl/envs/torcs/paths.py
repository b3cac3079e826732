"""Where the TORCS installation made by :mod:`.install` lives, and how TorcsEnv finds it.

Everything the installer writes goes under one prefix (``$TORCHRL_SRL_TORCS_HOME``, default
``~/.cache/torchrl-srl/torcs``); the system's TORCS folders are only read. ``install.json`` in the
prefix records the paths TorcsEnv needs and is written last, so its presence means "installed".
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

#: The robot module's name: the .so, its folder and the entry point all carry it.
BRIDGE_NAME = "srl_bridge"
#: The bridge's sources, built by the installer.
BRIDGE_SOURCE_DIR = Path(__file__).resolve().parent / "bridge"
INSTALL_COMMAND = "python -m torchrl_srl.envs.torcs.install"
MANIFEST_NAME = "install.json"


class TorcsNotInstalledError(RuntimeError):
    """TORCS or the bridge robot is missing; the message says how to install it."""


def bridge_source_hash() -> str:
    """Hash of the bridge's C++ sources: an installed .so built from other sources is stale."""
    digest = hashlib.sha256()
    for path in sorted(BRIDGE_SOURCE_DIR.glob("*.[ch]*")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def default_prefix() -> Path:
    env = os.environ.get("TORCHRL_SRL_TORCS_HOME")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "torchrl-srl" / "torcs"


@dataclass(frozen=True)
class TorcsInstall:
    """Paths of one installation (the fields of ``install.json``)."""

    torcs_bin: Path  # the real binary, never the /usr/games/torcs wrapper
    data_dir: Path  # TORCS's data (tracks, cars), also the binary's working directory
    system_lib_dir: Path  # the system LIBDIR: modules/, lib/ (libtgf, librobottools, ...), drivers/
    lib_dir: Path  # the private LIBDIR: our driver plus links to the system modules
    config_dir: Path  # template for the per-instance local (config) directory
    bridge_hash: str  # hash of the bridge sources the .so was built from

    @property
    def bridge_so(self) -> Path:
        return self.lib_dir / "drivers" / BRIDGE_NAME / f"{BRIDGE_NAME}.so"

    def to_json(self) -> str:
        return json.dumps({k: str(v) for k, v in self.__dict__.items()}, indent=2)

    @classmethod
    def from_json(cls, text: str) -> TorcsInstall:
        raw = json.loads(text)
        return cls(
            **{k: (v if k == "bridge_hash" else Path(v)) for k, v in raw.items()},
        )


def load_install(prefix: Path | None = None) -> TorcsInstall:
    """The installation under ``prefix``, checked; raises :class:`TorcsNotInstalledError`."""
    prefix = Path(prefix) if prefix is not None else default_prefix()
    manifest = prefix / MANIFEST_NAME
    hint = f"run `{INSTALL_COMMAND}` (installs Debian's torcs and builds the bridge robot)"
    if not manifest.is_file():
        raise TorcsNotInstalledError(f"TORCS bridge is not installed under {prefix}: {hint}")
    try:
        install = TorcsInstall.from_json(manifest.read_text())
    except (ValueError, TypeError) as err:
        raise TorcsNotInstalledError(f"{manifest} is unreadable ({err}): {hint}") from err
    for path in (install.torcs_bin, install.bridge_so, install.config_dir, install.data_dir):
        if not path.exists():
            raise TorcsNotInstalledError(f"{path} is missing (installation incomplete): {hint}")
    if install.bridge_hash != bridge_source_hash():
        raise TorcsNotInstalledError(
            f"the bridge robot under {prefix} was built from other sources than this checkout's: {hint}"
        )
    return install
