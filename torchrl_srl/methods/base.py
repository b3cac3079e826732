"""What every updater shares: a method is a :class:`Method` in :data:`METHODS`, the updater
class whose :meth:`~BaseUpdater.update` takes its updates; :class:`BaseUpdater` holds the one
optimiser step they all take.

The registrations themselves are in :mod:`torchrl_srl.methods.registry`, which imports the
updater classes; this module comes before them, so that they can look methods up.
"""

from __future__ import annotations

import logging
import time
from collections import defaultdict
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase

from torchrl_srl.methods import sampling
from torchrl_srl.objectives import DynamicLossScaling, SRLLoss, sum_losses
from torchrl_srl.registry import Registry

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Method:
    """``updater``: the class whose :meth:`~BaseUpdater.update` takes the method's updates (the
    train loop and pre-training build that class; any other one refuses the method);
    ``needs_srl_terms``: the updater refuses the method without SRL terms; where it may be
    used: by the train loop (``online``), as a pre-training objective (``pretraining``), or
    on-line after pre-training (``after_pretraining``)."""

    updater: type[BaseUpdater]
    needs_srl_terms: bool
    online: bool = False
    pretraining: bool = False
    after_pretraining: bool = False


METHODS: Registry[Method] = Registry("method")


class BaseUpdater:
    """The method, replay sampling and the optimiser step of an updater.

    A subclass builds its losses and then ``self.optimizer`` over their parameters, and takes a
    method's updates in :meth:`update`.

    Args:
        method: a name in :data:`METHODS` whose ``updater`` this class is (or a base of it).
        has_srl_terms: whether the updater was given SRL terms (``needs_srl_terms``).
        reward_scale: the losses see ``("next", "reward")`` times this (:meth:`sample`).
        max_grad_norm: optional clipping of the gradient's 2-norm before each step.
        compile: ``torch.compile`` each loss on its first use (same maths).
    """

    #: the actions its agent takes: the env's ``actions`` (``discrete`` or ``continuous``)
    actions = "discrete"
    #: whether its model's own ``policy`` explores (an actor's entropy), rather than an
    #: epsilon-greedy policy on its Q-network (``rl.epsilon``)
    explores_by_policy = False

    def __init__(
        self,
        method: str,
        *,
        has_srl_terms: bool,
        reward_scale: float,
        max_grad_norm: float | None,
        compile: bool,
    ) -> None:
        runs = METHODS.get(method).updater
        if not isinstance(self, runs):
            accepted = tuple(
                name
                for name in METHODS
                if isinstance(self, METHODS.get(name).updater)
                or issubclass(METHODS.get(name).updater, type(self))
            )
            raise ValueError(
                f"{type(self).__name__} does not run method {method!r} ({runs.__name__} does): "
                f"expected one of {accepted}"
            )
        if METHODS.get(method).needs_srl_terms and not has_srl_terms:
            raise ValueError(f"method {method!r} needs at least one SRL term, got none")
        if not reward_scale > 0:
            raise ValueError(f"reward_scale must be a positive number, got {reward_scale!r}")
        if not isinstance(compile, bool):
            raise ValueError(f"compile must be true or false, got {compile!r}")
        self.method = method
        self.reward_scale = float(reward_scale)
        self.max_grad_norm = max_grad_norm
        self.optimizer: torch.optim.Optimizer  # the subclass's, over its losses' parameters
        self.num_updates = 0  # gradient steps taken, all phases
        self.compile = compile
        self.compile_s = 0.0  # seconds spent compiling (first calls of the compiled losses)
        #: ``srl.coefs=dynamic``: re-measures the c_i while learning (:meth:`scale_dynamically`)
        self.dynamic: DynamicLossScaling | None = None
        self._compiled: dict[int, object] = {}  # id(loss module) -> its compiled forward

    def scale_dynamically(
        self, *, refresh_every: int, horizon: int, loss: SRLLoss | None = None
    ) -> DynamicLossScaling:
        """Keep the c_i at the paper's rule while learning (``srl.coefs=dynamic``): measured on
        ``loss`` (default ``sim_loss``: the SRL terms and the RL term, the reference) every
        ``refresh_every`` updates that step on SRL terms, averaged over ``horizon`` updates,
        set on every composition (:meth:`set_coefs`)."""
        self.dynamic = DynamicLossScaling(
            loss if loss is not None else self.sim_loss,
            refresh_every=refresh_every,
            horizon=horizon,
            apply=self.set_coefs,
        )
        return self.dynamic

    def dynamic_state(self) -> dict:
        """The dynamic scaling's averages for a checkpoint (nothing with fixed c_i)."""
        return {} if self.dynamic is None else {"dynamic": self.dynamic.state_dict()}

    def load_dynamic_state(self, state: dict) -> None:
        if self.dynamic is not None:
            if "dynamic" not in state:
                raise ValueError(
                    "srl.coefs=dynamic, but the checkpoint holds no dynamic scaling (it was "
                    "made with fixed c_i)"
                )
            self.dynamic.load_state_dict(state["dynamic"])

    #: False: replay batches come from the buffer's own ``sample`` (``torchrl_fast_paths``).
    torchrl_fast_paths = True

    def sample(self, replay_buffer, num_experiences: int) -> TensorDictBase:
        """``num_experiences`` from replay (:func:`~torchrl_srl.methods.sampling.sample`), with
        the rewards the losses learn from."""
        if self.torchrl_fast_paths:
            batch = sampling.sample(replay_buffer, num_experiences)
        else:
            batch = replay_buffer.sample(num_experiences)
        if self.reward_scale != 1.0:
            batch.set(("next", "reward"), batch.get(("next", "reward")) * self.reward_scale)
        return batch

    def _losses(self, loss_module: SRLLoss, batch: TensorDictBase) -> TensorDictBase:
        if not self.compile:
            return loss_module(batch)
        compiled = self._compiled.get(id(loss_module))
        if compiled is not None:
            return compiled(batch)
        compiled = self._compiled[id(loss_module)] = torch.compile(loss_module)
        start = time.perf_counter()
        losses = compiled(batch)
        elapsed = time.perf_counter() - start
        self.compile_s += elapsed
        log.info("compiled %s in %.1f s", type(loss_module).__name__, elapsed)
        return losses

    def step(self, loss_module: SRLLoss, batch: TensorDictBase, metrics: dict) -> None:
        """One optimiser step on the sum of ``loss_module``'s ``loss*`` entries; every entry is
        appended to ``metrics[key]``."""
        if self.dynamic is not None and getattr(loss_module, "terms", None):
            # An update on SRL terms: the c_i it uses may be re-measured first, on its batch.
            refreshed = self.dynamic.observe(batch)
            for name, value in (refreshed or {}).items():
                metrics[f"coef_{name}"].append(torch.tensor(value))
        losses = self._losses(loss_module, batch)
        total = sum_losses(losses)
        self.optimizer.zero_grad(set_to_none=True)
        if isinstance(total, torch.Tensor):  # an int: every term weighted 0, nothing to learn
            total.backward()
        if self.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(
                self.optimizer.param_groups[0]["params"], self.max_grad_norm
            )
        self.optimizer.step()
        self.num_updates += 1
        for key, value in losses.items():
            metrics[key].append(value.detach())

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        """Take ``num_updates`` updates (:meth:`step`) on batches of ``batch_size`` drawn from
        replay (:meth:`sample`), in the method's order."""
        raise NotImplementedError(f"{type(self).__name__} takes no updates")

    def run(self, replay_buffer, num_updates: int, batch_size: int) -> dict[str, float]:
        """``num_updates`` updates of this method on batches of ``batch_size`` from replay.

        Returns the mean of every logged loss entry over the updates.
        """
        metrics: dict[str, list] = defaultdict(list)
        if num_updates <= 0:
            return {}
        self.update(replay_buffer, num_updates, batch_size, metrics)
        return {key: torch.stack(values).mean().item() for key, values in metrics.items()}
