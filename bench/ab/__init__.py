"""A/B helpers for the bench scripts: a checkout against a git revision, in one process.

``bench/env_ab.py``, ``bench/camera_ab.py`` and ``bench/training_rate.py`` use them; a script in ``bench/`` imports them as
``from ab import ...`` (Python puts the script's folder first on ``sys.path``).
"""

from ab.revision import Revision, import_package_at, load_file_at
from ab.runs import ab_parser, interleaved_ms_per_step, parse_ab_args, report

__all__ = [
    "Revision",
    "ab_parser",
    "import_package_at",
    "interleaved_ms_per_step",
    "load_file_at",
    "parse_ab_args",
    "report",
]
