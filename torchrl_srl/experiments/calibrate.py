"""Choose the c_i once for every run of a grid (§IV) and write them as a committed table.

    python -m torchrl_srl.experiments.calibrate        # coefs/procedural_pixels_track_car.yaml
    python -m torchrl_srl.experiments.calibrate --tracks torcs --modalities track,car

A table belongs to a setting, a track set and a sensor set (its name:
:func:`~torchrl_srl.experiments.coefs.table_name`): the gradient norms the rule balances depend
on both. For each train track of the track set's pool (and each seed) it runs the ``alt``
recipe up to its first update, where the run calibrates by the paper's rule
(``srl.coefs=auto``: each SRL term's embedding-gradient 2-norm equal to the RL term's, §III-A;
``srl.qfix_coef=auto``: Q-fix's equal to the RL term's after the drift of one SRL phase of
``srl.alt_phase_updates`` updates, §V), and reads the chosen values from its checkpoint. The
table holds their geometric mean over those runs: the same early-learning measurement a single
run makes, taken once for the whole grid.
"""

from __future__ import annotations

import argparse
import datetime
import math
import tempfile
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from torchrl_srl.envs.constants import OBSERVATION_KEYS
from torchrl_srl.errors import input_errors
from torchrl_srl.experiments.coefs import table_name
from torchrl_srl.experiments.grid import DEFAULT_TRACKS, track_pool
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.loop import train

DEFAULT_CONFIG_DIR = Path("recipes/config")


def calibrated_values(
    config_dir: Path, overrides: list[str], seeds: int, tracks: str = DEFAULT_TRACKS
) -> dict[str, float]:
    """c_i per term and ``qfix_coef``: geometric means over the train tracks of the track set
    ``tracks`` and the seeds."""
    logs: dict[str, list[float]] = {}
    pool = track_pool(config_dir, tracks)
    with initialize_config_dir(config_dir=str(config_dir.resolve()), version_base="1.3"):
        for seed in range(seeds):
            for track in pool:
                tests = ",".join(t for t in pool if t != track)
                cfg = compose(
                    config_name="alt_torcs",
                    overrides=[
                        f"tracks={tracks}",
                        f"env.train_track={track}",
                        f"env.test_tracks=[{tests}]",
                        f"seed={seed}",
                        *overrides,
                    ],
                )
                for name, value in _first_update_calibration(cfg).items():
                    logs.setdefault(name, []).append(math.log(value))
    return {name: math.exp(sum(values) / len(values)) for name, values in logs.items()}


def _first_update_calibration(cfg) -> dict[str, float]:
    """Run ``cfg`` until its first update (the calibration point); the values it chose."""
    first_update = cfg.buffer.min_size + 1
    cfg = OmegaConf.merge(
        cfg,
        {
            "srl": {"coefs": "auto", "qfix_coef": "auto"},
            "total_steps": first_update,
            # One step on each test track: the checkpoint needs an evaluation, nothing reads it.
            "eval": {"interval_steps": first_update, "steps": 1, "diagnostics_samples": 0},
            "checkpoint": {"interval_steps": first_update, "include_replay_buffer": False},
            "logger": {"progress_bar": False},
        },
    )
    with tempfile.TemporaryDirectory(prefix="calibrate-") as run_dir:
        train(cfg, run_dir)
        latest = Checkpointer(run_dir, {}).latest()
        updater = torch.load(latest / "state.pt", weights_only=False)["updater"]
    return {**updater["coefs"], "qfix_coef": updater["qfix_coef"]}


def write_table(path: Path, values: dict[str, float], command: str) -> None:
    def four_digits(value: float) -> float:
        return float(f"{value:.4g}")

    coefs = {name: four_digits(v) for name, v in sorted(values.items()) if name != "qfix_coef"}
    table = OmegaConf.create(
        {"srl": {"coefs": coefs, "qfix_coef": four_digits(values["qfix_coef"])}}
    )
    header = (
        "# @package _global_\n"
        "# c_i of eq. (9)/(10) and c_Qfix of eq. (10), chosen once for every run of a grid\n"
        "# (§IV). Written by torchrl_srl.experiments.calibrate (its docstring: how), do not edit:\n"
        f"#   {command}\n"
        f"# on {datetime.date.today().isoformat()}.\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + OmegaConf.to_yaml(table))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config-dir", type=Path, default=DEFAULT_CONFIG_DIR)
    parser.add_argument("--tracks", default=DEFAULT_TRACKS, help="track set: tracks/<name>.yaml")
    parser.add_argument(
        "--modalities",
        default=None,
        help="comma-separated sensors, e.g. track,car (default: the recipes' three)",
    )
    parser.add_argument(
        "--name", default=None, help="table name: coefs/<name>.yaml (default: the setting's)"
    )
    parser.add_argument("--seeds", type=int, default=1, help="seeds per train track")
    parser.add_argument("overrides", nargs="*", help="further recipe overrides")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    modalities = None if args.modalities is None else args.modalities.split(",")
    unknown = [m for m in modalities or () if m not in OBSERVATION_KEYS]
    if unknown or modalities == []:
        parser.error(f"--modalities={args.modalities}: expected some of {list(OBSERVATION_KEYS)}")
    name = args.name or table_name(args.tracks, modalities)
    overrides = list(args.overrides)
    if modalities is not None:
        overrides.insert(0, f"env.modalities=[{','.join(modalities)}]")
    with input_errors():  # an unknown track set or override: one short message
        track_pool(args.config_dir, args.tracks)
    values = calibrated_values(args.config_dir, overrides, args.seeds, args.tracks)
    path = args.config_dir / "coefs" / f"{name}.yaml"
    command = " ".join(
        ["python -m torchrl_srl.experiments.calibrate", f"--tracks {args.tracks}"]
        + ([f"--modalities {args.modalities}"] if modalities is not None else [])
        + ([f"--name {args.name}"] if args.name else [])
        + ([f"--seeds {args.seeds}"] if args.seeds != 1 else [])
        + args.overrides
    )
    write_table(path, values, command)
    print(f"wrote {path}:\n{path.read_text()}")


if __name__ == "__main__":
    main()
