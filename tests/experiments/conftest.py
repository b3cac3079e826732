import json
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from torchrl_srl.experiments.grid import TRACK_POOL

CONFIG_DIR = Path(__file__).resolve().parents[2] / "recipes" / "config"


def write_run(
    run_dir: Path,
    train_track: str,
    *,
    level: float,
    seed: int,
    total_steps=200,
    interval=100,
    first_episode=True,
    diagnostics=None,
) -> None:
    """The small records of one finished run, as train() writes them: rewards grow with
    ``level`` (the better variant has the higher level)."""
    run_dir.mkdir(parents=True)
    tests = [t for t in TRACK_POOL if t != train_track]
    config = {
        "total_steps": total_steps,
        "eval": {"interval_steps": interval},
        "env": {"train_track": train_track, "test_tracks": tests},
    }
    OmegaConf.save(OmegaConf.create(config), run_dir / "config.yaml")
    episodes = [
        {
            "env_steps": steps,
            "episode": index,
            "mean_reward": base + level * index + 0.1 * seed,
            "track": train_track,
        }
        for index, (steps, base) in enumerate([(40, 0.0), (90, 1.0), (150, 1.5), (200, 2.0)])
        if first_episode or index > 0
    ]
    (run_dir / "episodes.jsonl").write_text("".join(json.dumps(e) + "\n" for e in episodes))
    evaluations = []
    for steps, gain in ((interval + 4, 0.5), (total_steps, 1.0)):
        for offset, track in enumerate(tests):
            record = {
                "env_steps": steps,
                "track": track,
                "train_track": train_track,
                "mean_reward": level * gain + 0.2 * offset + 0.05 * seed,
            }
            if diagnostics is not None:
                record["diagnostics"] = {name: value * gain for name, value in diagnostics.items()}
            evaluations.append(record)
    (run_dir / "eval.jsonl").write_text("".join(json.dumps(e) + "\n" for e in evaluations))


@pytest.fixture
def results_folder(tmp_path):
    """A finished two-variant grid (alt better than rl), 2 seeds x 4 train tracks."""
    folder = tmp_path / "fig3-tiny"
    runs = []
    for variant, level in (("rl", 1.0), ("alt", 2.0)):
        for seed in range(2):
            for track in TRACK_POOL:
                run = f"{variant}/{track}/seed{seed}"
                write_run(
                    folder / run,
                    track,
                    level=level,
                    seed=seed,
                    diagnostics={"probe_r2/track_pos": level / 4, "train/knn_mse": 1 / level},
                )
                runs.append({"variant": variant, "train_track": track, "seed": seed, "dir": run})
    manifest = {
        "experiment": "fig3",
        "figure": "fig3",
        "budget": "tiny",
        "seeds": 2,
        "variants": ["rl", "alt"],
        "compare": [["alt", "rl"]],
        "runs": runs,
    }
    OmegaConf.save(OmegaConf.create(manifest), folder / "experiment.yaml")
    return folder
