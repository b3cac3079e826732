"""The private TorchRL names our fast paths rely on, imported in this one place (torchrl 0.15.0,
tensordict 0.15.7).

Each fast path replaces a TorchRL piece for speed and has its stock equivalent one switch away
(``torchrl_fast_paths=false``, :data:`FAST_PATHS_KEY`): a TorchRL upgrade that breaks one of the
names below breaks only the fast paths, and the stock run is there to compare against.

Imported here (private functions):

- ``torchrl.envs.common._cache_value``: caches the env's step_mdp plan
  (:mod:`torchrl_srl.envs.fastpath`);
- ``torchrl.envs.utils._make_compatible_policy``, ``_terminated_or_truncated``: the set-up and
  the stop test of ``EnvBase.rollout``, reused by the recording rollout (same module);
- ``torchrl.objectives.utils._select_action_value``: DQN's Q(s, a) of the taken action
  (:mod:`torchrl_srl.objectives.dqn`);
- ``torchrl.data.replay_buffers.storages.utils._collate_id``: the replay buffer's default
  collate function, which the direct sampler checks for (:mod:`torchrl_srl.methods.sampling`).

Read or overridden on TorchRL objects (private attributes, no import):

- ``EnvBase._step_proc_data``, ``_step_mdp``, ``_post_step_mdp_hooks``, ``_has_dynamic_specs``,
  ``_torchrl_native_autoreset`` (``CompleteStepMixin``);
- ``DQNLoss._reduce_loss``, ``_maybe_get_priority_weight``, ``_clear_weakrefs``
  (``DoubleDQNLoss.forward``);
- ``TensorDictReplayBuffer._storage``, ``_sampler``, ``_transform``, ``_collate_fn``,
  ``_increment_counter`` and ``LazyTensorStorage._rand_given_ndim`` (the direct sampler);
- tensordict's ``TensorDict._tensordict``, ``_new_unsafe``, ``_maybe_names`` (the step_mdp and
  the recording, building tensordicts without their checks).

The fast paths and their stock equivalents (``docs/benchmarks.md`` measures each):

- ``CompleteStepMixin.step``/``rollout`` -> ``EnvBase.step``/``rollout``;
- :class:`~torchrl_srl.training.collection.EpisodeCollector` -> TorchRL's ``Collector``;
- :class:`~torchrl_srl.objectives.DoubleDQNLoss` -> ``DQNLoss(double_dqn=True, delay_value=True)``;
- :func:`~torchrl_srl.methods.sampling.sample` -> ``TensorDictReplayBuffer.sample``.
"""

from torchrl.data.replay_buffers.storages.utils import _collate_id
from torchrl.envs.common import _cache_value
from torchrl.envs.utils import _make_compatible_policy, _terminated_or_truncated
from torchrl.objectives.utils import _select_action_value

#: The config key that switches the fast paths off (``false``: TorchRL's own pieces).
FAST_PATHS_KEY = "torchrl_fast_paths"


def fast_paths(cfg) -> bool:
    """A run config's :data:`FAST_PATHS_KEY` (run directories saved before it existed: on)."""
    return bool(cfg.get(FAST_PATHS_KEY, True))


__all__ = [
    "FAST_PATHS_KEY",
    "_cache_value",
    "_collate_id",
    "_make_compatible_policy",
    "_select_action_value",
    "_terminated_or_truncated",
    "fast_paths",
]
