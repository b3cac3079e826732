"""Double DQN (eq. 2) as TorchRL's ``DQNLoss`` without its redundant parameter swaps.

TorchRL's ``DQNLoss(double_dqn=True)`` evaluates the value network three times per batch, each
inside ``TensorDictParams.to_module``: with ``value_network_params`` on s_t, with their detached
``.data`` on s_t+1 (the action choice) and with ``target_value_network_params`` on s_t+1. On this
model (26 parameter slots in a tree of ~30 modules) one swap in and out measured 0.1-0.4 ms
on the shared VM, against ~10 ms for the whole plain-PyTorch update. Two of them are
redundant:

- ``value_network_params`` *are* the value network's own ``nn.Parameter`` objects
  (``from_module(as_module=True)``), so swapping them in changes nothing: the network is called
  as it is (after checking that it still holds those tensors; otherwise it falls back to the
  swap, as after ``loss.to(...)``, which moves the parameters but not the network).
- evaluating with the detached ``.data`` equals evaluating the online network under
  ``torch.no_grad()``: same values, no gradient.

The target network is a real module: a copy of the value network whose parameter slots hold the
very tensors of ``target_value_network_params`` (bound once, re-bound after ``_apply`` or
``load_state_dict``). ``HardUpdate``/``SoftUpdate`` and ``load_state_dict`` write into those
tensors in place, so the copy always computes with the current target parameters, and no swap
is needed. The online and target passes only read action values, so they run the network
without its final ``QValueModule`` (when it has no action mask); the action choice runs all
of it. On the model's own layout (an ``EncoderStage`` -> a ``TensorDictModule`` head ->
``QValueModule``, :func:`~torchrl_srl.modules.model.tensor_q_network`) the three passes go on tensors: the same modules
called on the same tensors, without the tensordict copies and module dispatch around them,
which cost more than the vector-only model's own maths (the same numbers, bitwise; ``tests/
objectives/test_dqn.py``). Everything else is ``DQNLoss``'s: ``_AcceptedKeys``/``set_keys``, the value estimator
(``make_value_estimator(gamma=...)``), ``loss_function``, ``reduction``, prioritised weights,
the ``td_error`` priority written into the input, the ``"loss"`` output. The stock loss is one
switch away: ``make_dqn_loss(model, torchrl_fast_paths=False)`` (a run's ``torchrl_fast_paths``).

Gradient: into the online network only (through the ``embedding`` the batch holds when the
network reads it, see :class:`~torchrl_srl.modules.ReuseEmbedding`; the target copy encodes
s_t+1 itself). The action choice and the TD
target are computed under ``torch.no_grad()``, so no gradient flows through
``("next", "embedding")`` or into the target parameters, whatever the value network reads.
"""

from __future__ import annotations

import contextlib
import copy
import warnings

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential, dispatch
from tensordict.nn.params import TensorDictParams
from torch import nn
from torchrl.data import TensorSpec
from torchrl.modules import QValueModule
from torchrl.objectives import DQNLoss
from torchrl.objectives.utils import distance_loss

from torchrl_srl._torchrl_private import _select_action_value
from torchrl_srl.modules.model import tensor_q_network


class _Holding:
    """Whether ``module`` holds exactly the leaves of a ``TensorDictParams``, checked cheaply.

    The leaves are listed once with the dict each one sits in (its owner module's
    ``_parameters``, ``_buffers`` or, once bound with ``preserve_module_state=False``, its
    ``__dict__``): walking a ``TensorDictParams`` costs ~0.1 ms, :meth:`holds` then costs one
    dict lookup per leaf. ``reset`` drops the list, for when the leaves may have been replaced
    (``_apply``, ``load_state_dict``, a re-binding).
    """

    def __init__(self, module: nn.Module) -> None:
        self.module = module
        self.slots: list[tuple[dict, str, torch.Tensor]] | None = None

    def reset(self) -> None:
        self.slots = None

    def holds(self, params: TensorDictParams) -> bool:
        if self.slots is None:
            self.slots = []
            for key, leaf in params.items(True, True):
                *path, name = (key,) if isinstance(key, str) else key
                owner = self.module
                for part in path:
                    owner = getattr(owner, part)
                where = next(
                    (d for d in (owner._parameters, owner._buffers, owner.__dict__) if name in d),
                    owner.__dict__,
                )
                self.slots.append((where, name, leaf))
        return all(where.get(name) is leaf for where, name, leaf in self.slots)


class DoubleDQNLoss(DQNLoss):
    """``DQNLoss(double_dqn=True, delay_value=True)`` with one forward per network and no swaps.

    L_RL = ( Q(s_t, a_t) - [r_t + gamma (1 - terminated) Q'(s_t+1, argmax_a Q(s_t+1, a))] )^2
    (eq. 2 with the double-DQN target), Q' the target network (target encoder and target head).

    Same constructor arguments as ``DQNLoss`` less ``double_dqn``/``delay_value`` (always on).
    ``target_value_network_params`` are the target parameters, as in ``DQNLoss``: build
    ``HardUpdate``/``SoftUpdate`` on this loss; :attr:`target_value_network` is the module that
    computes with them. Replacing leaves of ``value_network_params`` or
    ``target_value_network_params`` by hand (rather than writing into them) is not supported,
    as for TorchRL's target updaters, which also keep references to the leaves.

    >>> from torchrl.objectives import HardUpdate
    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> from torchrl_srl.objectives import make_dqn_loss
    >>> model = make_srl_model(("track", "car"))
    >>> dqn = make_dqn_loss(model)  # a DoubleDQNLoss with gamma 0.95
    >>> target_updater = HardUpdate(dqn, value_network_update_interval=500)
    >>> batch = random_transitions(8, ("track", "car"))
    >>> loss = dqn(batch)["loss"]
    >>> loss.requires_grad, batch["td_error"].shape  # td_error: for prioritised replay
    (True, torch.Size([8, 1]))
    """

    def __init__(
        self,
        value_network: TensorDictModuleBase | nn.Module,
        *,
        loss_function: str = "l2",
        action_space: str | TensorSpec | None = None,
        reduction: str | None = None,
        use_prioritized_weights: str | bool = "auto",
    ) -> None:
        with warnings.catch_warnings():
            # DQNLoss's own annotations cover value_network(_params); ours are inherited.
            warnings.filterwarnings("ignore", message="The name .* wasn't part of the annotations")
            super().__init__(
                value_network,
                loss_function=loss_function,
                delay_value=True,
                double_dqn=True,
                action_space=action_space,
                reduction=reduction,
                use_prioritized_weights=use_prioritized_weights,
            )
        # Not registered (like value_network): its slots hold target_value_network_params'
        # tensors, which the loss already owns.
        self.__dict__["target_value_network"] = self._make_target_network()
        self.__dict__["_online"] = _Holding(self.value_network)
        self.__dict__["_target"] = _Holding(self.target_value_network)
        # The online and target passes read action values only.
        self.__dict__["_online_values"] = _action_value_modules(self.value_network)
        self.__dict__["_target_values"] = _action_value_modules(self.target_value_network)
        # Both networks on tensors, or neither (the tensordict path: any other network).
        keys = (self.tensor_keys.action_value, self.tensor_keys.action)
        online = tensor_q_network(self.value_network, *keys)
        target = tensor_q_network(self.target_value_network, *keys)
        self.__dict__["_tensor_layouts"] = (online, target) if online and target else None
        self.register_load_state_dict_post_hook(lambda module, _: module._forget_leaves())

    def _make_target_network(self) -> nn.Module:
        # Its own parameters are replaced by the target tensors when first bound.
        return copy.deepcopy(self.value_network).requires_grad_(False)

    def _forget_leaves(self) -> None:
        self._online.reset()
        self._target.reset()

    def _apply(self, fn, *args, **kwargs):
        out = super()._apply(fn, *args, **kwargs)
        self._forget_leaves()
        return out

    def _online_network(self) -> contextlib.AbstractContextManager:
        if self._online.holds(self.value_network_params):
            return contextlib.nullcontext()
        return self.value_network_params.to_module(self.value_network, preserve_module_state=False)

    def _bind_target(self) -> None:
        params = self.target_value_network_params
        if not self._target.holds(params):
            params.to_module(
                self.target_value_network, return_swap=False, preserve_module_state=False
            )
            self._target.reset()
            if not self._target.holds(params):
                raise RuntimeError("could not bind target_value_network_params to the target copy")

    def _action_values(self, tensordict: TensorDictBase):
        """Q(s_t, .) with gradient, the greedy next action argmax_a Q(s_t+1, a) and the target
        Q'(s_t+1, .): on tensors for the model's layout, else through the networks' modules."""
        keys = self.tensor_keys
        if self._tensor_layouts is not None:
            online, target = self._tensor_layouts
            following = tensordict.get("next")
            with self._online_network():
                action_value = online.values(tensordict)
                with torch.no_grad():
                    next_action = online.greedy(online.values(following))
            with torch.no_grad():
                self._bind_target()
                return action_value, next_action, target.values(following)
        td = tensordict.copy()
        with self._online_network():
            action_value = _run(self._online_values, td).get(keys.action_value)
            following = td.get("next")
            with torch.no_grad():
                next_action = self.value_network(following.copy()).get(keys.action)
        with torch.no_grad():
            self._bind_target()
            next_pred_val = _run(self._target_values, following.copy()).get(keys.action_value)
        return action_value, next_action, next_pred_val

    @dispatch
    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        keys = self.tensor_keys
        action_value, next_action, next_pred_val = self._action_values(tensordict)
        pred_val = _select_action_value(
            self.action_space, tensordict.get(keys.action), action_value
        )
        with torch.no_grad():
            next_value = _select_action_value(
                self.action_space, next_action, next_pred_val, keepdim=True
            )
            # TD0 reads the rewards and done flags only.
            target_value = self.value_estimator.value_estimate(tensordict, next_value=next_value)
            target_value = target_value.squeeze(-1)
            priority = (pred_val - target_value).pow(2).unsqueeze(-1)
        if tensordict.device is not None:
            priority = priority.to(tensordict.device)
        tensordict.set(keys.priority, priority, inplace=True)
        loss = distance_loss(pred_val, target_value, self.loss_function)
        loss = self._reduce_loss(
            loss, tensordict=tensordict, weights=self._maybe_get_priority_weight(tensordict)
        )
        td_out = TensorDict(loss=loss)
        self._clear_weakrefs(tensordict, td_out, "value_network_params")
        return td_out


def _action_value_modules(network: nn.Module) -> tuple[nn.Module, ...]:
    """The modules of ``network`` up to the action values: all but its final ``QValueModule``
    when it is a sequence ending in one without an action mask (the usual DQN layout), else
    ``network`` itself. A pass that only reads the action values then skips the argmax and the
    action encoding (and the sequence's own bookkeeping). With a mask, the QValueModule
    rewrites the masked values, so it stays.
    """
    if (
        isinstance(network, TensorDictSequential)
        and len(network.module) > 1
        and isinstance(network.module[-1], QValueModule)
        and network.module[-1].action_mask_key is None
    ):
        return tuple(network.module[:-1])
    return (network,)


def _run(modules: tuple[nn.Module, ...], tensordict: TensorDictBase) -> TensorDictBase:
    for module in modules:
        tensordict = module(tensordict)
    return tensordict
