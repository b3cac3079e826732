"""A run's JSON-lines records (``episodes.jsonl``, ``eval.jsonl``), read by one reader.

A record is one JSON object on a line of its own. The last line of a file may lack its newline
while its run writes it (or if a kill cut it short): that one is left out. Any other line that is
not a record stops the reader with the file and line number, since resuming or reporting past it
would silently drop or shift records.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def read_records(path: Path) -> list[dict[str, Any]]:
    """The records of ``path``; ``ValueError`` naming the file and line of a damaged one."""
    return [record for _, record in numbered_records(path)]


def numbered_records(path: Path) -> Iterator[tuple[str, dict[str, Any]]]:
    """Each record of ``path`` with its line as written (without the newline)."""
    lines = path.read_text().split("\n")
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        unfinished = number == len(lines)  # no newline after it yet
        try:
            record = json.loads(line)
        except json.JSONDecodeError as err:
            if unfinished:
                return
            raise ValueError(
                f"{path}, line {number}: a damaged record ({err.msg}, column {err.colno}); "
                "expected one JSON object per line: repair or remove that line"
            ) from None
        if not isinstance(record, dict):
            raise ValueError(
                f"{path}, line {number}: expected a JSON object per line, got {line[:40]!r}"
            )
        yield line, record
