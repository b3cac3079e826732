"""Code as of a git revision, imported next to this checkout's in the same process."""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType

PACKAGE = "torchrl_srl"


def _git(*command: str, rev: str) -> bytes:
    try:
        return subprocess.run(["git", *command], capture_output=True, check=True).stdout
    except subprocess.CalledProcessError as err:
        message = err.stderr.decode().strip()
        raise SystemExit(f"--base {rev!r}: git {command[0]} failed: {message}") from err


def _is_package_module(name: str) -> bool:
    return name == PACKAGE or name.startswith(PACKAGE + ".")


class Revision:
    """The package as of git revision ``rev``, extracted (``git archive``) into ``folder``
    with the other ``paths`` (e.g. ``recipes/config``), to be imported before this checkout's.

    :meth:`load` imports modules of it; they and what they import are then moved aside to
    ``base_<name>`` in ``sys.modules``, so that this checkout's package imports afresh and each
    side keeps the code it was built with. :meth:`active` puts the revision's modules back under
    their own names for a while, so that imports its code runs late (inside functions) find the
    revision's modules too.
    """

    def __init__(self, rev: str, folder: Path, paths: Sequence[str] = ()) -> None:
        archive = _git("archive", "--format=tar", rev, PACKAGE, *paths, rev=rev)
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(folder, filter="data")
        self.rev = rev
        self.folder = Path(folder)
        self._own: dict[str, ModuleType] = {}

    def load(self, modules: Sequence[str]) -> dict[str, ModuleType]:
        """Import ``modules`` (dotted names) of the revision; call it before anything imports
        this checkout's package. Returns name -> module."""
        if any(_is_package_module(name) for name in sys.modules):
            raise SystemExit(f"{PACKAGE} was imported before the base: run the script directly")
        sys.path.insert(0, str(self.folder))
        try:
            loaded = {name: importlib.import_module(name) for name in modules}
        finally:
            sys.path.pop(0)
        self._own = _take_package_modules()
        sys.modules.update({"base_" + name: module for name, module in self._own.items()})
        return loaded

    @contextlib.contextmanager
    def active(self) -> Iterator[None]:
        """The revision's modules under the package's names (this checkout's moved aside)."""
        checkout = _take_package_modules()
        sys.modules.update(self._own)
        try:
            yield
        finally:
            self._own = _take_package_modules()
            sys.modules.update(checkout)


def _take_package_modules() -> dict[str, ModuleType]:
    return {n: sys.modules.pop(n) for n in [n for n in sys.modules if _is_package_module(n)]}


def import_package_at(rev: str, folder: Path, module: str) -> ModuleType:
    """``module`` (e.g. ``"torchrl_srl.envs.procedural"``) of the package as of git revision
    ``rev``, extracted into ``folder`` (:class:`Revision`). Call it before anything imports
    this checkout's package."""
    return Revision(rev, folder).load([module])[module]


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
