"""Code as of a git revision, imported next to this checkout's in the same process."""

from __future__ import annotations

import importlib
import importlib.util
import io
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path
from types import ModuleType

PACKAGE = "torchrl_srl"


def _git(*command: str, rev: str) -> bytes:
    try:
        return subprocess.run(["git", *command], capture_output=True, check=True).stdout
    except subprocess.CalledProcessError as err:
        message = err.stderr.decode().strip()
        raise SystemExit(f"--base {rev!r}: git {command[0]} failed: {message}") from err


def import_package_at(rev: str, folder: Path, module: str) -> ModuleType:
    """``module`` (e.g. ``"torchrl_srl.envs.procedural"``) of the package as of git revision
    ``rev``, extracted into ``folder``.

    The base's modules are then moved aside to ``base_<name>`` in ``sys.modules``, so that this
    checkout's package imports afresh and each side keeps the code it was built with. Call it
    before anything imports this checkout's package.
    """
    if any(name == PACKAGE or name.startswith(PACKAGE + ".") for name in sys.modules):
        raise SystemExit(f"{PACKAGE} was imported before the base: run the script directly")
    archive = _git("archive", "--format=tar", rev, PACKAGE, rev=rev)
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    sys.path.insert(0, str(folder))
    try:
        base = importlib.import_module(module)
    finally:
        sys.path.pop(0)
    for name in [n for n in sys.modules if n == PACKAGE or n.startswith(PACKAGE + ".")]:
        sys.modules["base_" + name] = sys.modules.pop(name)
    return base


def load_file_at(rev: str, path: str, name: str) -> ModuleType:
    """The single module file ``path`` as of git revision ``rev``, imported as ``name`` (its own
    imports resolve to this checkout's package)."""
    source = _git("show", f"{rev}:{path}", rev=rev)
    with tempfile.TemporaryDirectory() as folder:
        file = Path(folder) / f"{name}.py"
        file.write_bytes(source)
        spec = importlib.util.spec_from_file_location(name, file)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return module
