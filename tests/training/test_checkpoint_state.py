"""A checkpoint of a run's learning state restores every tensor and counter of it: the model, the
target network, Adam's moments, the update counters, the coefficients, the update schedule and
the best-so-far parameters. A piece left out of save or load fails here."""

import pytest
import torch

from tests.methods.agents import FixedBatches, make_updater
from torchrl_srl.methods import UpdateSchedule
from torchrl_srl.training.checkpoint import Checkpointer
from torchrl_srl.training.evaluation import BestParameters


def make_run(method, seed, replay=None):
    """The components train() checkpoints; with ``replay``, a few updates into a run."""
    # A long target interval: the target stays the initial copy while the online net moves.
    updater = make_updater(method, seed=seed, target_update_interval=1000)
    schedule = UpdateSchedule(sample_reuse=16, batch_size=48)
    best = BestParameters()
    if replay is not None:
        schedule.updates_for(7)  # 2 updates handed out, 1/3 owed
        best.offer(updater.model, 0.25)
        updater.run(replay, num_updates=3, batch_size=16)  # the model moves past the best copy
        updater.set_coefs({name: 0.5 + i for i, name in enumerate(updater.coefs())})
        updater.set_coefs({}, qfix_coef=0.7)
        for loss in updater.compositions:
            if loss.terms:
                loss.srl_coef = 0.25  # c_SRL is a buffer a schedule may change during a run
    return {"updater": updater, "schedule": schedule, "best": best}


def learning_state(run) -> dict[str, dict[str, object]]:
    """Every tensor and number of the run's learning state, read from the live objects, grouped."""
    updater = run["updater"]
    parameters = dict(updater.model.named_parameters())
    optimiser = {
        f"{name}.{key}": value
        for name, parameter in parameters.items()
        for key, value in updater.optimizer.state.get(parameter, {}).items()
    }
    best = run["best"]
    return {
        "model": dict(updater.model.state_dict()),
        "target": dict(updater.dqn.target_value_network_params.flatten_keys(".").items()),
        "optimiser moments": optimiser,
        "counters": {
            "num_updates": updater.num_updates,
            "target_updater": updater.target_updater.counter,
        },
        "coefficients": {  # per composition the method built
            **{
                f"{i}.{name}": value
                for i, loss in enumerate(updater.compositions)
                for name, value in loss.coefs().items()
            },
            **{f"{i}.srl_coef": float(c.srl_coef) for i, c in enumerate(updater.compositions)},
            "qfix_coef": updater.qfix_coef,
        },
        "schedule": run["schedule"].state_dict(),
        "best": {"best_mean_reward": best.best_mean_reward, **(best.state or {})},
    }


def same(a, b) -> bool:
    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        return isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor) and torch.equal(a, b)
    return a == b


def differing(saved, restored) -> list[str]:
    out = []
    for group, entries in saved.items():
        other = restored[group]
        if set(entries) != set(other):
            out.append(f"{group}: keys {sorted(set(entries) ^ set(other))}")
        out += [f"{group}: {k}" for k in entries if k in other and not same(entries[k], other[k])]
    return out


@pytest.mark.parametrize("method", ["rl", "sim", "alt"])
def test_load_restores_every_tensor_and_counter_of_the_saved_run(method, replay, tmp_path):
    saved = make_run(method, seed=0, replay=replay)
    Checkpointer(tmp_path, saved).save(100, {"env_steps": 100})
    restored = make_run(method, seed=1)  # what a resumed train() builds before loading
    before = differing(learning_state(saved), learning_state(restored))
    # Each group differs before loading, so that leaving any one out of the checkpoint shows.
    assert {entry.split(":")[0] for entry in before} == learning_state(saved).keys()

    assert Checkpointer(tmp_path, restored).load() == {"env_steps": 100}
    assert differing(learning_state(saved), learning_state(restored)) == []

    # And the two continue as one: the same updates give the same parameters.
    batches = FixedBatches(replay[:64])
    for run in (saved, restored):
        run["updater"].run(batches, num_updates=2, batch_size=16)
    assert differing(learning_state(saved), learning_state(restored)) == []
