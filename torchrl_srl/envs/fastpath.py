"""Per-step fast paths of ``EnvBase`` for envs whose ``_step`` output is complete by construction.

Every step, TorchRL's ``EnvBase`` runs a completion pass over ``_step``'s output (reshape the
reward to its spec, fill in missing done flags) and a generic ``step_mdp`` that moves the entries
of ``"next"`` to a new root key by key. For an env that drives one car of a fast simulator
(TorcsEnv), these two cost about as much as the simulator's round trip. :class:`CompleteStepMixin`
replaces them with what they amount to when ``_step`` always emits the reward and every done flag
at their specs' shapes: no completion, and a one-pass ``step_mdp`` with the same result as
TorchRL's (``tests/envs/torcs/test_torcs_env.py`` checks both against TorchRL's on real steps).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from tensordict import TensorDict, TensorDictBase, is_tensor_collection
from torchrl.data import Composite
from torchrl.envs.common import _cache_value


class _NextRootPlan(NamedTuple):
    dropped: frozenset[str]  # root entries not carried over: "next", "_reset", reward, done
    leaves: tuple[str, ...]  # entries taken from "next" as they are
    nested: tuple[tuple[str, tuple[str, ...]], ...]  # taken leaf by leaf into a fresh tensordict


class CompleteStepMixin:
    """Mix in before ``EnvBase`` (``class Env(CompleteStepMixin, EnvBase)``) when ``_step``
    returns a plain ``TensorDict`` holding the reward and every done flag at their specs' shapes
    and dtypes. With ``run_type_checks`` EnvBase's own pass (with its dtype checks) runs; specs
    with keys deeper than one level, nested reward or done keys, or state entries, and input of
    any other structure (lazy stacks, tensorclasses, a nested observation missing from "next")
    use TorchRL's ``step_mdp``."""

    def _step_proc_data(self, next_tensordict_out: TensorDictBase) -> TensorDictBase:
        if self.run_type_checks:
            return super()._step_proc_data(next_tensordict_out)
        return next_tensordict_out

    @property
    def _step_mdp(self):
        plan = self._next_root_plan
        return super()._step_mdp if plan is None else self._next_root

    @property
    @_cache_value
    def _next_root_plan(self) -> _NextRootPlan | None:
        """What step_mdp keeps, takes from "next" and rebuilds (None: TorchRL's step_mdp)."""
        flat = (*self.reward_keys, *self.done_keys)
        if not all(isinstance(key, str) for key in flat) or self.full_state_spec.keys():
            return None
        nested = []
        for key, spec in self.full_observation_spec.items():
            if isinstance(spec, Composite):
                if any(isinstance(sub, Composite) for sub in spec.values()):
                    return None
                nested.append((key, tuple(spec.keys())))
        nested_keys = {key for key, _ in nested}
        leaves = [key for key in self.full_observation_spec.keys() if key not in nested_keys]
        return _NextRootPlan(
            dropped=frozenset(("next", "_reset", *flat, *nested_keys)),
            leaves=(*leaves, *self.done_keys),
            nested=tuple(nested),
        )

    def _next_root(self, tensordict: TensorDictBase) -> TensorDictBase:
        """TorchRL's step_mdp (``_StepMDP(env, exclude_action=False)``): the input's entries but
        "next", reward and done flags (nested ones as fresh tensordicts), then the observations
        and done flags of "next"; built in one pass with ``_new_unsafe``."""
        plan = self._next_root_plan
        root = tensordict._tensordict if type(tensordict) is TensorDict else {}
        nxt = root.get("next")
        if type(nxt) is not TensorDict:
            return super()._step_mdp(tensordict)
        nxt = nxt._tensordict
        for key, _ in plan.nested:
            if type(nxt.get(key)) is not TensorDict or type(root.get(key, nxt)) is not TensorDict:
                return super()._step_mdp(tensordict)
        entries = {}
        for key, value in root.items():
            if key in plan.dropped:
                continue
            if type(value) is not torch.Tensor and is_tensor_collection(value):
                value = value.copy()
            entries[key] = value
        for key in plan.leaves:
            if key in nxt:
                entries[key] = nxt[key]
        for key, leaves in plan.nested:
            source, kept = nxt[key], root.get(key)
            sub = dict(kept._tensordict) if kept is not None else {}
            values = source._tensordict
            for leaf in leaves:
                if leaf in values:
                    sub[leaf] = values[leaf]
            entries[key] = TensorDict._new_unsafe(
                sub, batch_size=source.batch_size, device=source.device
            )
        return TensorDict._new_unsafe(
            entries,
            batch_size=tensordict.batch_size,
            device=tensordict.device,
            names=tensordict._maybe_names(),
        )
