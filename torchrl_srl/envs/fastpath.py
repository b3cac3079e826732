"""Per-step fast paths of ``EnvBase`` for envs whose ``_step`` output is complete by construction.

Every step, TorchRL's ``EnvBase`` runs a completion pass over ``_step``'s output (reshape the
reward to its spec, fill in missing done flags) and a generic ``step_mdp`` that moves the entries
of ``"next"`` to a new root key by key. For an env that drives one car of a fast simulator
(TorcsEnv), these two cost about as much as the simulator's round trip. :class:`CompleteStepMixin`
replaces them with what they amount to when ``_step`` always emits the reward and every done flag
at their specs' shapes: no completion, and a one-pass ``step_mdp`` with the same result as
TorchRL's (``tests/envs/torcs/test_torcs_env.py`` checks both against TorchRL's on real steps).

It also gives ``rollout`` a recording loop. TorchRL's keeps every step's tensordict in a list and
stacks them at the end, so each step leaves ~23 Python objects alive for the whole rollout (one
car of TorcsEnv: 15 tensors, 4 tensordicts, 4 dicts). Surviving young collections, they make
Python's cyclic garbage collector run full collections over the ~345k objects that importing
torch and torchrl leaves (0.2-0.5 s each, one per ~4k steps): 50-70 us per step, more than
TorchRL's own per-step work, then the final stack adds ~30 us per step. The recording loop copies
each step's leaves into preallocated tensors with one ``torch._foreach_copy_`` and keeps nothing
of a step, so the collector finds no survivors; the result is the one TorchRL's ``rollout`` gives
(``tests/envs/test_fastpath.py`` and the envs' tests compare the two).
"""

from __future__ import annotations

import operator
from typing import NamedTuple

import torch
from tensordict import LazyStackedTensorDict, TensorDict, TensorDictBase, is_tensor_collection
from torchrl.data import Composite
from torchrl.envs import EnvBase

from torchrl_srl._torchrl_private import (
    _cache_value,
    _make_compatible_policy,
    _terminated_or_truncated,
)

#: The smallest number of steps a recording allocates for at once (it doubles when full).
_FIRST_CAPACITY = 64
_DTYPE, _SHAPE = operator.attrgetter("dtype"), operator.attrgetter("shape")
_REQUIRES_GRAD = operator.attrgetter("requires_grad")


def _getter(keys: list):
    """``items(container)`` -> the tuple of ``container[k]`` for ``keys`` (itemgetter's, also for
    zero or one key)."""
    if len(keys) > 1:
        return operator.itemgetter(*keys)
    return lambda container: tuple(container[k] for k in keys)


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
    use TorchRL's ``step_mdp``. :func:`use_fast_paths` ``(env, False)`` runs EnvBase's own
    ``step``, ``step_mdp`` and ``rollout`` throughout."""

    #: False: every method here is EnvBase's (the config's ``torchrl_fast_paths=false``).
    torchrl_fast_paths = True

    def _step_proc_data(self, next_tensordict_out: TensorDictBase) -> TensorDictBase:
        if self.run_type_checks or not self.torchrl_fast_paths:
            return super()._step_proc_data(next_tensordict_out)
        return next_tensordict_out

    def step(self, tensordict: TensorDictBase) -> TensorDictBase:
        """:meth:`EnvBase.step` for the common input (a plain unlocked ``TensorDict`` of the env's
        batch size and device, with no ``"next"`` or ``"_step"`` entry): ``_step``'s output,
        through ``_step_proc_data``, becomes its ``"next"`` without the generic checks and
        merges; anything else goes through EnvBase's."""
        if (
            not self.torchrl_fast_paths
            or type(tensordict) is not TensorDict
            or tensordict.batch_size != self.batch_size
            or tensordict.is_locked
        ):
            return super().step(tensordict)
        entries = tensordict._tensordict
        if "next" in entries or "_step" in entries:
            return super().step(tensordict)
        out = self._step_proc_data(self._step(tensordict))
        if (
            type(out) is not TensorDict
            or out.batch_size != tensordict.batch_size
            or (tensordict.device is not None and out.device != tensordict.device)
        ):
            tensordict.set("next", out)  # what EnvBase.step does: checks, casts to the device
        else:
            entries["next"] = out
        return tensordict

    @property
    def _step_mdp(self):
        if not self.torchrl_fast_paths or self._next_root_plan is None:
            return super()._step_mdp
        return self._next_root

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
                sub, batch_size=source.batch_size, device=source.device, nested=False
            )
        return TensorDict._new_unsafe(
            entries,
            batch_size=tensordict.batch_size,
            device=tensordict.device,
            names=tensordict._maybe_names(),
            nested=False,
        )

    def rollout(
        self,
        max_steps: int,
        policy=None,
        callback=None,
        *,
        actions=None,
        auto_reset: bool = True,
        auto_cast_to_device: bool = False,
        break_when_any_done: bool | None = None,
        break_when_all_done: bool | None = None,
        return_contiguous: bool | None = False,
        tensordict: TensorDictBase | None = None,
        set_truncated: bool = False,
        out=None,
        trust_policy: bool = False,
        storing_device=None,
        set_state: bool = False,
    ) -> TensorDictBase:
        """:meth:`EnvBase.rollout` (same arguments, same result) with a recording loop that keeps
        no Python object of a step alive (see the module's docstring). ``callback``, ``actions``,
        ``auto_cast_to_device``, ``break_when_all_done``, ``set_truncated``, ``out``,
        ``storing_device``, post-step-mdp hooks and dynamic specs run TorchRL's loop."""
        generic = (
            not self.torchrl_fast_paths
            or callback is not None
            or actions is not None
            or auto_cast_to_device
            or break_when_all_done
            or set_truncated
            or out is not None
            or storing_device is not None
            or not isinstance(max_steps, int)
            or max_steps < 1
            or self._post_step_mdp_hooks is not None
            or self.__dict__.get("_torchrl_native_autoreset", False)
            or self._has_dynamic_specs
        )
        if generic:
            return super().rollout(
                max_steps,
                policy,
                callback,
                actions=actions,
                auto_reset=auto_reset,
                auto_cast_to_device=auto_cast_to_device,
                break_when_any_done=break_when_any_done,
                break_when_all_done=break_when_all_done,
                return_contiguous=return_contiguous,
                tensordict=tensordict,
                set_truncated=set_truncated,
                out=out,
                trust_policy=trust_policy,
                storing_device=storing_device,
                set_state=set_state,
            )
        if break_when_any_done is None:
            break_when_any_done = True
        if policy is None:
            policy = self.rand_action
        else:
            policy = _make_compatible_policy(
                policy, self.observation_spec, env=self, fast_wrap=True, trust_policy=trust_policy
            )
        if auto_reset:
            tensordict = self.reset(tensordict, set_state=set_state)
        elif tensordict is None:
            raise RuntimeError("tensordict must be provided when auto_reset is False")
        else:
            tensordict = self.maybe_reset(tensordict)

        recording = _Recording(max_steps, tensordict.ndim)
        done_spec = self.output_spec["full_done_spec"]
        for step in range(max_steps):
            tensordict.update(policy(tensordict))
            if step == max_steps - 1:  # the env is left as the last step left it, not reset
                recording.add(self.step(tensordict))
                break
            if break_when_any_done:
                stepped = self.step(tensordict)
                tensordict = self._step_mdp(stepped)
                recording.add(stepped)
                if _terminated_or_truncated(tensordict, full_done_spec=done_spec, key=None):
                    break
            else:
                stepped, tensordict = self.step_and_maybe_reset(tensordict)
                recording.add(stepped)
        result = recording.result(return_contiguous)
        result.refine_names(..., "time")
        return result


def use_fast_paths(env: EnvBase, enabled: bool) -> EnvBase:
    """``env`` with :class:`CompleteStepMixin`'s fast paths on, or off (``enabled=False``:
    EnvBase's ``step``, ``step_mdp`` and ``rollout``); an env without them as it is."""
    if isinstance(env, CompleteStepMixin):
        env.torchrl_fast_paths = bool(enabled)
    return env


class _Recording:
    """A rollout's steps, copied as they come into tensors allocated for them, time after the
    batch dims (where TorchRL's rollout stacks it); the capacity doubles when full, up to
    ``max_steps``. Leaves of one dtype and device with one feature dim are copied together, with
    one ``torch.cat`` into a row of a shared buffer; others one by one. From the first step whose
    structure (nested keys, shapes, dtypes; plain ``TensorDict``s and tensors only, no names)
    differs from the first step's, or that holds a tensor requiring grad (a policy run outside
    ``torch.no_grad``: TorchRL's stack keeps the autograd graph), it keeps the steps'
    tensordicts in a list instead and stacks them as TorchRL's rollout does."""

    def __init__(self, max_steps: int, time_dim: int) -> None:
        self.max_steps, self.dim, self.steps, self.capacity = max_steps, time_dim, 0, 0
        # The first step's structure: its tensordicts in depth-first order as (parent slot, key,
        # keys, batch size, device, [(entry, leaf index or node slot, is a leaf)]), its leaves'
        # (shape, dtype, device) in the order of the copy plan below.
        self.nodes: list[tuple] = []
        self.leaves: list[tuple[torch.Size, torch.dtype, torch.device]] = []
        # Copy plan: groups of consecutive leaves (start, stop, width) copied by one torch.cat
        # into their buffer, then the single leaves from ``first_single`` on, each into its own.
        self.groups: list[tuple[int, int, int]] = []
        self.first_single = 0
        self.checks: list[tuple] = []
        self.kinds: list[list] = []
        self.in_plan_order = None
        self.buffers: list[torch.Tensor] = []
        self.listed: list[TensorDictBase] | None = None

    def add(self, td: TensorDictBase) -> None:
        if self.listed is None and not self.nodes and not self._plan(td):
            self.listed = []
        if self.listed is not None:
            self.listed.append(td.copy())
            return
        sources = self._sources(td)
        if sources is None:
            self.listed = [*self.result(True).unbind(self.dim), td.copy()]
            return
        if self.steps == self.capacity:
            self._grow()
        step, dim, buffers = self.steps, self.dim, self.buffers
        for buffer, (start, stop, _) in zip(buffers, self.groups, strict=False):
            torch.cat(sources[start:stop], dim=-1, out=buffer.select(dim, step))
        singles = len(self.groups)
        if singles < len(buffers):
            torch._foreach_copy_(
                [buffer.select(dim, step) for buffer in buffers[singles:]],
                sources[self.first_single :],
            )
        self.steps += 1

    def result(self, return_contiguous: bool | None) -> TensorDictBase:
        if self.listed is not None:
            if return_contiguous:
                return torch.stack(self.listed, self.dim)
            return LazyStackedTensorDict.maybe_dense_stack(self.listed, self.dim)
        dim, steps = self.dim, self.steps
        held = [buffer.narrow(dim, 0, steps) for buffer in self.buffers]
        values = []
        for buffer, (start, stop, _) in zip(held, self.groups, strict=False):
            offset = 0
            for shape, _, _ in self.leaves[start:stop]:
                width = shape[-1]
                values.append(buffer.narrow(-1, offset, width).contiguous())
                offset += width
        for buffer in held[len(self.groups) :]:
            values.append(buffer if steps == self.capacity else buffer.clone())
        return self._build(0, values)

    def _build(self, slot: int, values: list[torch.Tensor]) -> TensorDict:
        _, _, _, batch, device, items = self.nodes[slot]
        entries = {
            name: values[index] if leaf else self._build(index, values)
            for name, index, leaf in items
        }
        batch = (*batch[: self.dim], self.steps, *batch[self.dim :])
        return TensorDict._new_unsafe(
            entries, batch_size=torch.Size(batch), device=device, nested=False
        )

    def _plan(self, td: TensorDictBase) -> bool:
        """Records the first step's structure and the copy plan; False if it is not plain."""
        found = []  # (node slot, key, value)

        def visit(node, parent: int, key: str | None) -> bool:
            if type(node) is not TensorDict or node._maybe_names() is not None:
                return False
            slot, items = len(self.nodes), []
            self.nodes.append(
                (parent, key, frozenset(node._tensordict), node.batch_size, node.device, items)
            )
            for name, value in node._tensordict.items():
                if type(value) is TensorDict:
                    items.append((name, len(self.nodes), False))
                    if not visit(value, slot, name):
                        return False
                elif type(value) is torch.Tensor and not value.requires_grad:
                    items.append((name, len(found), True))
                    found.append((slot, name, value))
                else:
                    return False
            return True

        if not visit(td, -1, None):
            self.nodes = []
            return False
        batch = td.batch_size[: self.dim]
        grouped: dict[tuple, list[int]] = {}
        singles = []
        for index, (_, _, value) in enumerate(found):
            if value.dim() == self.dim + 1 and value.shape[: self.dim] == batch:
                grouped.setdefault((value.dtype, value.device), []).append(index)
            else:
                singles.append(index)
        order = [index for indices in grouped.values() for index in indices] + singles
        position = {index: place for place, index in enumerate(order)}
        for node in self.nodes:
            items = node[-1]
            items[:] = [(name, position[i] if leaf else i, leaf) for name, i, leaf in items]
        self.leaves = [(v.shape, v.dtype, v.device) for _, _, v in (found[i] for i in order)]
        start = 0
        for indices in grouped.values():
            width = sum(found[i][2].shape[-1] for i in indices)
            self.groups.append((start, start + len(indices), width))
            start += len(indices)
        self.first_single = start
        # What _sources checks: node by node in depth-first order (parent slot, key, keys, a
        # getter of the node's leaves), then the leaves' types, dtypes, shapes and grad flags.
        self.checks = [
            (parent, key, keys, _getter([name for s, name, _ in found if s == slot]))
            for slot, (parent, key, keys, _, _, _) in enumerate(self.nodes)
        ]
        dfs = sorted(range(len(found)), key=lambda i: found[i][0])  # stable: node, then entry
        self.kinds = [
            [type(found[i][2]) for i in dfs],
            [found[i][2].dtype for i in dfs],
            [found[i][2].shape for i in dfs],
        ]
        self.in_plan_order = _getter([dfs.index(i) for i in order])
        return True

    def _sources(self, td: TensorDictBase) -> tuple[torch.Tensor, ...] | None:
        """The step's leaves in the plan's order, or None if its structure differs."""
        found, nodes = [], []
        for parent, key, keys, leaves in self.checks:
            node = td if parent < 0 else nodes[parent].get(key)
            if type(node) is not TensorDict:
                return None
            entries = node._tensordict
            if entries.keys() != keys:
                return None
            nodes.append(entries)
            found.extend(leaves(entries))
        types, dtypes, shapes = self.kinds
        if (
            list(map(type, found)) != types
            or list(map(_DTYPE, found)) != dtypes
            or list(map(_SHAPE, found)) != shapes
            or any(map(_REQUIRES_GRAD, found))
        ):
            return None
        return self.in_plan_order(found)

    def _grow(self) -> None:
        held, dim = self.capacity, self.dim
        self.capacity = min(self.max_steps, max(_FIRST_CAPACITY, 2 * held))
        buffers = []
        for start, _, width in self.groups:
            shape, dtype, device = self.leaves[start]
            buffers.append(
                torch.empty((*shape[:dim], self.capacity, width), dtype=dtype, device=device)
            )
        for shape, dtype, device in self.leaves[self.first_single :]:
            buffers.append(
                torch.empty((*shape[:dim], self.capacity, *shape[dim:]), dtype=dtype, device=device)
            )
        if held:
            torch._foreach_copy_([b.narrow(dim, 0, held) for b in buffers], self.buffers)
        self.buffers = buffers
