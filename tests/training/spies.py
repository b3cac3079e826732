"""Records of what a train() run did inside, for tests that check state rather than files."""

import copy
import dataclasses
import json

from torchrl_srl.envs.procedural.camera import Camera
from torchrl_srl.methods import METHODS, Updater
from torchrl_srl.training import run


def record_updaters(monkeypatch) -> list:
    """The Updaters train() and pre-training build, in order, each with ``initial_state`` (its
    model's state when built, after any ``init.model``) and ``loss_names`` (every entry its
    updates logged). Calibration's probe copies (``replica``) are not among them."""
    built = []

    def recorded(updater_class: type[Updater]) -> type[Updater]:
        class Recorded(updater_class):
            def __init__(self, model, method, **settings):
                super().__init__(model, method, **settings)
                self.initial_state = copy.deepcopy(model.state_dict())
                self.loss_names = set()
                built.append(self)

            def replica(self):
                clone = super().replica()
                built.remove(clone)
                return clone

            def run(self, *args, **kwargs):
                metrics = super().run(*args, **kwargs)
                self.loss_names.update(metrics)
                return metrics

        return Recorded

    # Updaters are built as their method's registry entry names them.
    entries = {
        name: dataclasses.replace(entry, updater=recorded(entry.updater))
        if issubclass(entry.updater, Updater)
        else entry
        for name, entry in METHODS._entries.items()
    }
    monkeypatch.setattr(METHODS, "_entries", entries)
    return built


def record_evaluations(monkeypatch) -> list:
    """A copy of the parameters train() hands the evaluator, per evaluation."""
    given = []

    class Recorded(run.Evaluator):
        def __call__(self, state, live_model):
            given.append(copy.deepcopy(state))
            return super().__call__(state, live_model)

    monkeypatch.setattr(run, "Evaluator", Recorded)
    return given


def record_rendered_frames(monkeypatch) -> set[bytes]:
    """The bytes of every image the stand-in's cameras render."""
    frames = set()
    render = Camera.render

    def recording(self, *args, **kwargs):
        images = render(self, *args, **kwargs)
        frames.update(image.numpy().tobytes() for image in images)
        return images

    monkeypatch.setattr(Camera, "render", recording)
    return frames


def run_records(run_dir) -> list[list[dict]]:
    """A run's episode and evaluation records (``episodes.jsonl``, ``eval.jsonl``) without the
    run directory each names, so that two runs' records compare."""
    records = [
        [json.loads(line) for line in (run_dir / name).read_text().splitlines()]
        for name in ("episodes.jsonl", "eval.jsonl")
    ]
    for record in (*records[0], *records[1]):
        record.pop("run")
    return records
