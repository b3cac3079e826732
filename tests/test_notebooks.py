"""The committed notebooks: stored without outputs, and importing the checkout they live in.

nbmake executes them as part of the suite (``testpaths`` in pyproject.toml); these checks keep
the files themselves reviewable: outputs (images, tracebacks, timings) would make every run a diff.
"""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
#: The first code cell's line that makes ``import torchrl_srl`` resolve to this checkout.
CHECKOUT_LINE = "sys.path.insert(0, str(REPO_ROOT))"


def _code_cells(path: Path) -> list[dict]:
    return [cell for cell in json.loads(path.read_text())["cells"] if cell["cell_type"] == "code"]


def test_the_notebooks_folder_holds_notebooks():
    assert NOTEBOOKS, "notebooks/ has no .ipynb files"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_stored_without_outputs(path):
    dirty = [
        index
        for index, cell in enumerate(_code_cells(path))
        if cell.get("outputs") or cell.get("execution_count") is not None
    ]
    assert not dirty, (
        f"{path.name}: code cells {dirty} carry outputs or execution counts; clear them "
        "(Jupyter: Edit > Clear Outputs of All Cells) before committing"
    )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_first_imports_the_checkout_it_lives_in(path):
    # Without it the kernel imports whichever torchrl_srl is installed, maybe another checkout.
    first = "".join(_code_cells(path)[0]["source"])
    assert CHECKOUT_LINE in first, f"{path.name}: first code cell lacks {CHECKOUT_LINE!r}"
