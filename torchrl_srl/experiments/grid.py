"""Named experiments (``recipes/config/experiment/<name>.yaml``) expanded into their runs.

An experiment lists variants; each variant is a recipe config plus overrides (and, for an
ablation, ``without: [terms]``: the paper's SRL terms that the launch's sensors observe, less
those, written out as the run's ``srl.terms``), or ``from: <experiment>``, which names the run of the same variant in that experiment (fig4's K = 16 is
fig3's ``rl``: the same config is never run twice). A grid is variant x train track x seed, each
train track tested on the other three of :data:`TRACK_POOL` (§IV). A run's identity (the
experiment that owns its variant, variant, train track, seed, budget and track set) decides its
directory::

    <results_root>/<owner>-<budget>/<variant>/<train track>/seed<N>          # the stand-in
    <results_root>/<owner>-<tracks>-<budget>/<variant>/<train track>/seed<N>  # e.g. tracks=torcs

The track set is a recipe ``tracks`` config (``recipes/config/tracks/<tracks>.yaml``): its
train track and test tracks are the pool.

An experiment with ``shared_dataset: true`` (fig6) also has one collection run,
``<owner>-<budget>/dataset``, that every pre-training run reads (``pretrain.dataset``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from torchrl_srl.objectives.registry import PAPER_TERMS

#: §IV: "a pool of four tracks for training and testing"; train on one, test on the other three.
TRACK_POOL = ("track1", "track2", "track3", "track4")
#: The recipes' default track set (``recipes/config/tracks/procedural.yaml``), whose pool is above.
DEFAULT_TRACKS = "procedural"
#: The recipe whose runs are three stages (collect, pre-train, train), records under ``train/``.
PRETRAIN_RECIPE = "pretrain_torcs"
DATASET_ID = "dataset"


@dataclass(frozen=True)
class RunSpec:
    """One plain recipe run of a grid.

    ``run_id`` is the run's directory relative to the results root and the name a launched job
    is given; ``overrides`` are the recipe overrides that make the run (``python
    recipes/<recipe>.py <overrides>`` is the same run, apart from the shared c_i).
    """

    run_id: str
    recipe: str
    overrides: tuple[str, ...]
    variant: str
    train_track: str | None
    seed: int

    @property
    def records_subdir(self) -> str:
        """Where config.yaml, episodes.jsonl, eval.jsonl and model.pt of the run lie."""
        return "train" if self.recipe == PRETRAIN_RECIPE and self.variant != DATASET_ID else ""


def experiment_names(config_dir: Path) -> list[str]:
    return sorted(p.stem for p in (config_dir / "experiment").glob("*.yaml"))


def load_experiment(config_dir: Path, name: str) -> DictConfig:
    """The experiment's yaml; an unknown name lists the known ones."""
    path = config_dir / "experiment" / f"{name}.yaml"
    if not path.exists():
        raise ValueError(
            f"unknown experiment {name!r}: expected one of {experiment_names(config_dir)}"
        )
    return OmegaConf.load(path)


def resolve_variant(
    config_dir: Path, experiment: DictConfig, variant: str
) -> tuple[str, DictConfig]:
    """(owning experiment, the variant's definition), following ``from:`` links."""
    seen = []
    while True:
        if variant not in experiment.variants:
            raise ValueError(
                f"unknown variant {variant!r} of experiment {experiment.name!r}: expected one of "
                f"{list(experiment.variants)}"
            )
        definition = experiment.variants[variant]
        if "from" not in definition:
            return experiment.name, definition
        seen.append(experiment.name)
        if definition["from"] in seen:
            raise ValueError(f"variant {variant!r}: 'from' links loop through {seen}")
        experiment = load_experiment(config_dir, definition["from"])


def observed_terms(modalities: list[str] | None) -> list[str]:
    """The paper's SRL terms a sensor set can train (``None``: the recipes' three sensors): an
    auto-encoding term needs its modality, every other term reads only the embeddings."""
    return [
        term
        for term in PAPER_TERMS
        if not term.startswith("autoencoding_")
        or modalities is None
        or term.removeprefix("autoencoding_") in modalities
    ]


def ablation_terms(variant: str, without: list[str], modalities: list[str] | None) -> list[str]:
    """The terms of an ablation ``variant`` for a sensor set: those observed, less ``without``.
    Refuses a variant that names an unknown term or, for this sensor set, drops nothing (it
    would run the full method again under another name)."""
    unknown = [term for term in without if term not in PAPER_TERMS]
    if unknown:
        raise ValueError(
            f"variant {variant!r}: without={list(without)} names {unknown}, expected terms of "
            f"{list(PAPER_TERMS)}"
        )
    observed = observed_terms(modalities)
    if not set(without) & set(observed):
        raise ValueError(
            f"variant {variant!r}: without={list(without)} drops none of the terms the sensors "
            f"{modalities} train ({observed})"
        )
    return [term for term in observed if term not in without]


def folder_name(experiment: str, budget: str, tracks: str = DEFAULT_TRACKS) -> str:
    if tracks == DEFAULT_TRACKS:
        return f"{experiment}-{budget}"
    return f"{experiment}-{tracks}-{budget}"


def track_pool(config_dir: Path, tracks: str) -> tuple[str, ...]:
    """The pool of the recipes' track set ``tracks``: its train track, then its test tracks."""
    path = config_dir / "tracks" / f"{tracks}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in (config_dir / "tracks").glob("*.yaml"))
        raise ValueError(f"unknown tracks {tracks!r}: expected one of {known}")
    env = OmegaConf.load(path).env
    return (env.train_track, *env.test_tracks)


def expand_grid(
    config_dir: Path,
    experiment: DictConfig,
    *,
    seeds: int,
    budget: str,
    results_root: Path,
    variants: list[str] | None = None,
    train_tracks: list[str] | None = None,
    tracks: str = DEFAULT_TRACKS,
    modalities: list[str] | None = None,
) -> list[RunSpec]:
    """Every run of ``experiment``, the shared dataset first.

    ``variants`` and ``train_tracks`` restrict the grid to those (a partial grid; each train
    track is still tested on the other three of the pool). ``tracks`` names the track set
    (:func:`track_pool`); every run gets ``tracks=<tracks>``, and ``env.modalities=[...]`` when
    ``modalities`` is given (the folder's manifest records it: see ``launch_pending``).

    ``results_root`` only enters the overrides that name another run's directory (the shared
    dataset); identities and ``run_id`` stay relative to it.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds must be a positive int, got {seeds!r}")
    chosen = list(experiment.variants) if variants is None else list(variants)
    pool = track_pool(config_dir, tracks)
    train_on = list(pool) if train_tracks is None else list(train_tracks)
    unknown = [t for t in train_on if t not in pool]
    if unknown:
        raise ValueError(f"unknown train tracks {unknown}: expected some of {list(pool)}")
    folder = {}  # owner -> its folder name
    runs: list[RunSpec] = []
    for variant in chosen:
        owner, definition = resolve_variant(config_dir, experiment, variant)
        recipe = definition.recipe
        overrides = [*definition.get("overrides", []), f"budget={budget}", f"tracks={tracks}"]
        if "without" in definition:
            terms = ablation_terms(variant, list(definition.without), modalities)
            overrides.append(f"srl.terms=[{','.join(terms)}]")
        if modalities is not None:
            overrides.append(f"env.modalities=[{','.join(modalities)}]")
        folder[owner] = folder_name(owner, budget, tracks)
        if recipe == PRETRAIN_RECIPE:
            dataset = dataset_spec(owner, budget, tracks)
            if dataset not in runs:
                runs.insert(0, dataset)
            overrides.append(f"pretrain.dataset='{Path(results_root) / dataset.run_id}'")
        for seed in range(seeds):
            for train_track in train_on:
                tests = ",".join(t for t in pool if t != train_track)
                runs.append(
                    RunSpec(
                        run_id=f"{folder[owner]}/{variant}/{train_track}/seed{seed}",
                        recipe=recipe,
                        overrides=(
                            *overrides,
                            f"env.train_track={train_track}",
                            f"env.test_tracks=[{tests}]",
                            f"seed={seed}",
                        ),
                        variant=variant,
                        train_track=train_track,
                        seed=seed,
                    )
                )
    return runs


def dataset_spec(owner: str, budget: str, tracks: str = DEFAULT_TRACKS) -> RunSpec:
    """The one collection run a pre-training grid shares (seed 0; the pretrain config's track)."""
    return RunSpec(
        run_id=f"{folder_name(owner, budget, tracks)}/{DATASET_ID}",
        recipe=PRETRAIN_RECIPE,
        overrides=(f"budget={budget}", f"tracks={tracks}", "seed=0"),
        variant=DATASET_ID,
        train_track=None,
        seed=0,
    )
