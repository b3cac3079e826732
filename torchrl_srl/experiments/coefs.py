"""The c_i table a grid shares (§IV: "the individual loss scaling terms are the same in all our
experiments. They were chosen once").

A table is ``recipes/config/coefs/<name>.yaml`` (written by
``python -m torchrl_srl.experiments.calibrate``): ``srl.coefs`` (term -> c_i) and
``srl.qfix_coef``. It is also a config group, so one run can use it by hand
(``python recipes/alt_torcs.py +coefs=procedural``).
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf


def load_coefs_table(config_dir: Path, name: str) -> DictConfig:
    path = Path(config_dir) / "coefs" / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise ValueError(f"unknown coefs table {name!r}: expected one of {known}")
    return OmegaConf.load(path).srl


def with_shared_coefs(cfg: DictConfig, table: DictConfig) -> DictConfig:
    """``cfg`` with the table's values in place of ``auto``; values a variant sets stay.

    Only the terms this run has are given: an auto-encoding term whose modality the run does
    not observe is left out, as the run itself drops it.
    """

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
    return OmegaConf.merge(cfg, {"srl": srl})
