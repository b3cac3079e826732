"""The diagnostics sit below the harness that uses them: metrics only, importing neither
``torchrl_srl.training`` nor ``torchrl_srl.experiments``. The one exception is the package's
command line (``__main__``), which drives a saved run through ``experiments.evaluate``."""

import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import torchrl_srl.diagnostics as diagnostics

HARNESS = ("torchrl_srl.training", "torchrl_srl.experiments")
COMMAND_LINE = "__main__"
MODULES = [
    f"{diagnostics.__name__}.{info.name}"
    for info in pkgutil.iter_modules(diagnostics.__path__)
    if info.name != COMMAND_LINE
]


def _imported(path: Path) -> set[str]:
    """Every module name an ``import`` or ``from ... import`` of the file names (a name
    imported from a package counted as its submodule)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def _in_harness(name: str) -> bool:
    return any(name == layer or name.startswith(layer + ".") for layer in HARNESS)


def test_no_diagnostics_module_imports_training_or_experiments():
    files = [Path(diagnostics.__file__)] + [
        Path(importlib.util.find_spec(name).origin) for name in MODULES
    ]
    assert len(files) > 3  # the package's modules were found
    upward = {
        path.name: sorted(filter(_in_harness, _imported(path)))
        for path in files
        if any(map(_in_harness, _imported(path)))
    }
    assert upward == {}


def test_importing_every_diagnostics_module_loads_neither_training_nor_experiments():
    # A fresh interpreter: this test session has long imported the harness.
    code = (
        "import importlib, sys\n"
        f"for name in {MODULES!r}: importlib.import_module(name)\n"
        f"print(sorted(m for m in sys.modules if m.startswith({HARNESS!r})))"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert loaded.strip() == "[]"
