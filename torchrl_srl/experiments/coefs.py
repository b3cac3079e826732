"""The c_i table a grid shares (§IV: "the individual loss scaling terms are the same in all our
experiments. They were chosen once").

A table is ``recipes/config/coefs/<name>.yaml`` (written by
``python -m torchrl_srl.experiments.calibrate``): ``srl.coefs`` (term -> c_i) and
``srl.qfix_coef``. There is one per setting, a track set and a sensor set
(:func:`table_name`: ``procedural_pixels_track_car`` for the stand-in with all three sensors,
``torcs_track_car`` for real TORCS without the camera), since the gradient norms the rule
balances depend on both. An experiment with ``coefs: setting`` uses the table of its launch's
setting (:func:`setting_table`). A table is also a config group, so one run can use it by hand
(``python recipes/alt_torcs.py +coefs=procedural_pixels_track_car``).

Each run a grid gives the table records it as ``srl.coefs_table`` (its name and
:func:`table_sha256`) in its ``config.yaml``, the folder's manifest as ``coefs_table``; the
report refuses a folder whose runs used different tables.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_srl.envs.constants import OBSERVATION_KEYS

#: An experiment's ``coefs`` value for "the table of the launch's track set and sensors".
SETTING = "setting"


def table_name(track_set: str, modalities: Sequence[str] | None) -> str:
    """The table of a setting: ``<track set>_<sensors>``, sensors in their canonical order
    (``None``: the recipes' three).

    >>> table_name("torcs", ["car", "track"])
    'torcs_track_car'
    >>> table_name("procedural", None)
    'procedural_pixels_track_car'
    """
    sensors = OBSERVATION_KEYS if modalities is None else modalities
    return "_".join([track_set, *(key for key in OBSERVATION_KEYS if key in sensors)])


def calibrate_command(track_set: str, modalities: Sequence[str] | None) -> str:
    """The command that writes the table of a setting."""
    words = ["python -m torchrl_srl.experiments.calibrate", f"--tracks {track_set}"]
    if modalities is not None:
        words.append(f"--modalities {','.join(k for k in OBSERVATION_KEYS if k in modalities)}")
    return " ".join(words)


def setting_table(config_dir: Path, track_set: str, modalities: Sequence[str] | None) -> str:
    """The name of the setting's table; one line naming it and the command that makes it when
    there is none."""
    name = table_name(track_set, modalities)
    path = Path(config_dir) / "coefs" / f"{name}.yaml"
    if not path.exists():
        raise ValueError(
            f"no c_i table {path} for track_set={track_set}, modalities="
            f"{None if modalities is None else list(modalities)}: make it with "
            f"{calibrate_command(track_set, modalities)}"
        )
    return name


def load_coefs_table(config_dir: Path, name: str) -> DictConfig:
    path = Path(config_dir) / "coefs" / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise ValueError(f"unknown coefs table {name!r}: expected one of {known}")
    return OmegaConf.load(path).srl


def table_sha256(table: DictConfig) -> str:
    """A short hash of a table's values (c_i and c_Qfix), the same whatever the file's layout."""
    values = {"coefs": dict(sorted(table.coefs.items())), "qfix_coef": table.qfix_coef}
    return hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:16]


def table_record(name: str, table: DictConfig) -> dict[str, str]:
    """What a run's config and a manifest record of the table: its name and hash."""
    return {"name": name, "sha256": table_sha256(table)}


def with_shared_coefs(cfg: DictConfig, table: DictConfig, name: str | None = None) -> DictConfig:
    """``cfg`` with the table's values in place of ``auto``; values a variant sets stay. With
    ``name``, the run records the table (``srl.coefs_table``).

    Only the terms this run has are given: an auto-encoding term whose modality the run does
    not observe is left out, as the run itself drops it. ``rl`` trains no SRL term: it is
    returned as it is.
    """
    if cfg.method == "rl":
        return cfg

    def observed(term: str) -> bool:
        return not term.startswith("autoencoding_") or (
            term.removeprefix("autoencoding_") in cfg.env.modalities
        )

    srl = {}
    if cfg.srl.coefs == "auto":
        srl["coefs"] = {
            term: float(table.coefs[term])
            for term in cfg.srl.terms
            if term in table.coefs and observed(term)
        }
    if cfg.srl.qfix_coef == "auto":
        srl["qfix_coef"] = float(table.qfix_coef)
    if name is not None:
        srl["coefs_table"] = table_record(name, table)
    return OmegaConf.merge(cfg, {"srl": srl})
