"""README.md's code blocks, and the python blocks of docs/extending.md, run as written; README
stays short.

Python blocks are executed, each in a fresh namespace (their shapes and step counts are kept tiny
so that this stays fast). Shell lines that run a recipe compose its Hydra config with the line's
overrides (an unknown key or a bad value fails here, not in a user's terminal); ``python -m``
lines name importable modules. The install lines are pinned by ``tests/test_package.py``.
Every repository path and relative link in README.md and docs/ exists.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
_BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Where a token in backticks names a path of this repository.
_TOP_LEVEL = (
    "torchrl_srl/",
    "recipes/",
    "bench/",
    "docs/",
    "notebooks/",
    "tests/",
    "scripts/",
    ".ci/",
)


#: README is the front door: at most this many lines, the rest in docs/.
README_MAX_LINES = 250


def _blocks(language: str, text: str = README) -> list[str]:
    return [body for lang, body in _BLOCK.findall(text) if lang == language]


#: Documents whose python blocks run here (docs/torcs.md's need the real simulator).
EXECUTED = [ROOT / "README.md", ROOT / "docs" / "extending.md"]
#: (document, index) of every python block of those documents.
PYTHON_BLOCKS = [
    (document.relative_to(ROOT).as_posix(), index)
    for document in EXECUTED
    for index in range(len(_blocks("python", document.read_text())))
]


def _shell_lines() -> list[str]:
    lines = [line.strip() for block in _blocks("bash") for line in block.splitlines()]
    # The venv + pip lines install the package (tests/test_package.py checks them).
    return [line for line in lines if line.startswith("python ") and "pip install" not in line]


def _config_name(script: Path) -> str:
    match = re.search(r'config_name="([^"]+)"', script.read_text())
    assert match, f"{script} has no @hydra.main(config_name=...)"
    return match.group(1)


def test_readme_has_python_and_shell_examples():
    assert len(_blocks("python")) >= 2
    assert any(line.startswith("python recipes/") for line in _shell_lines())


def test_readme_is_short():
    lines = len(README.splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines, at most {README_MAX_LINES}"


@pytest.mark.parametrize(("document", "index"), PYTHON_BLOCKS, ids=lambda x: str(x))
def test_python_block_runs(document, index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # whatever a block writes stays out of the checkout
    code = _blocks("python", (ROOT / document).read_text())[index]
    exec(compile(code, f"{document} python block {index}", "exec"), {"__name__": "__readme__"})


@pytest.mark.parametrize("line", _shell_lines())
def test_readme_shell_line_names_a_real_command(line):
    words = shlex.split(line)
    if words[1] == "-m":
        assert importlib.util.find_spec(words[2]) is not None, f"no module {words[2]}"
        return
    script = ROOT / words[1]
    assert script.is_file(), f"README runs {words[1]}, which does not exist"
    if script.parent.name != "recipes":
        return
    config_dir = script.parent / "config"
    with initialize_config_dir(config_dir=str(config_dir), version_base="1.3"):
        compose(config_name=_config_name(script), overrides=words[2:])


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda d: d.name)
def test_paths_and_links_in_the_documents_exist(document):
    text = document.read_text()
    paths = [
        token.rstrip(".,")
        for token in re.findall(r"`([^`\s]+)`", text)
        if token.startswith(_TOP_LEVEL) and "<" not in token  # "<name>" is a placeholder
    ]
    missing = [p for p in paths if not (ROOT / p).exists()]
    links = re.findall(r"\]\(([^)#]+)\)|src=\"([^\"]+)\"", text)
    missing += [
        link
        for link in (a or b for a, b in links)
        if not link.startswith("http") and not (document.parent / link).exists()
    ]
    assert not missing, f"{document.name} names paths that do not exist: {missing}"
