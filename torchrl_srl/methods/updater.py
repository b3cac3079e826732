"""The integration methods of §III as update schedules over one shared model and optimiser.

- ``rl``: double-DQN updates on eq. (2).
- ``sim``: one optimiser step per batch on eq. (9): L_RL + c_SRL sum_i c_i L_SRL_i.
- ``alt``: pre-draw the batches of a phase, snapshot their Q-values (Q^i), run the SRL phase on
  eq. (10): c_Qfix L_Qfix + c_SRL sum_i c_i L_SRL_i, then the same number of RL updates on eq. (2)
  with the same batches. ``c_Qfix = 0`` is the paper's "alt without Q-fix".
- ``srl`` / ``srl_rl``: updates on the SRL terms alone, or on eq. (9), for pre-training on a
  fixed dataset (§V "Pre-training").

Each method's ``run`` is registered in :mod:`torchrl_srl.methods.registry` (:data:`METHODS`).

Every method runs ``num_updates`` batch updates when :meth:`Updater.run` is called (``alt`` runs
that many SRL updates and as many RL updates); :class:`~torchrl_srl.methods.UpdateSchedule`
decides how many. The target network is hard-updated every ``target_update_interval`` RL
updates (the paper only says "periodically").

Speed without other maths: Adam runs on all parameters at once (``foreach``: bitwise the
per-tensor loop's update, ~0.6 ms less per step on CPU, where it is not the default), and with
``compile=True`` each loss is ``torch.compile`` d on first use (the time it took is logged and
kept in :attr:`Updater.compile_s`); bench/training_rate.py measures both.

Other maths, off by default: ``precision="bf16"`` runs the pixel encoder's convolutions in the
updates' losses in bfloat16 (:func:`~torchrl_srl.modules.encoders.bf16_convolutions`); all else,
acting, evaluation and the Q-fix snapshot included, stays fp32. No learning check supports it
yet; docs/benchmarks.md has its speed.
"""

from __future__ import annotations

import copy
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence

import torch
from tensordict import TensorDictBase
from torchrl.objectives import HardUpdate

from torchrl_srl.methods.base import BaseUpdater
from torchrl_srl.modules import SRLModel, reading_embedding
from torchrl_srl.modules.encoders import bf16_convolutions
from torchrl_srl.objectives import (
    QFixLoss,
    SRLLoss,
    make_dqn_loss,
    make_srl_terms,
    sum_losses,
    unique_parameters,
)
from torchrl_srl.objectives.calibration import embedding_gradient_norm

#: ``Updater(precision=...)``: what the pixel encoder's convolutions compute in during updates.
PRECISIONS = ("fp32", "bf16")
#: ``Updater(qfix_actions=...)``: the action values eq. (11) keeps (``srl.qfix_actions``).
QFIX_ACTIONS = ("all", "taken")


class Updater(BaseUpdater):
    """Owns the losses, the one Adam optimiser and the target updater of an agent.

    Args:
        model: the agent's :class:`~torchrl_srl.modules.SRLModel`.
        method: a name registered in :data:`~torchrl_srl.methods.registry.METHODS` for this
            class (``sac`` is :class:`~torchrl_srl.methods.SACUpdater`'s).
        terms: SRL term names (``make_srl_terms``); ``probe``: those built probe-only.
        coefs: c_i per term; srl_coef: c_SRL; qfix_coef: c_Qfix (``alt`` only).
        qfix_actions: the action values eq. (11) holds in place: ``"all"`` (every action's
            Q-value) or ``"taken"`` (the stored action's only); see :class:`QFixLoss`.
        gamma: discount; lr, betas: Adam; max_grad_norm: optional clipping.
        target_update_interval: RL updates between hard target refreshes.
        alt_phase_updates: most updates per ``alt`` phase; a longer run alternates several
            phases, so that pre-drawn experiences stay bounded in memory.
        trainable: ``"all"`` or ``"q_head"`` (the representation fixed: only the RL decoder
            learns, §V "SR fixed").
        reward_scale: the losses see ``("next", "reward")`` times this (:meth:`sample` applies
            it); what the replay buffer stores, and every logged reward, stays unscaled.
        compile: ``torch.compile`` each loss on its first use (same maths).
        precision: ``"fp32"``, or ``"bf16"``: the pixel encoder's convolutions in the updates'
            losses in bfloat16 (other maths; parameters, gradients and Adam stay fp32).

    >>> from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> replay = TensorDictReplayBuffer(storage=LazyTensorStorage(100))
    >>> _ = replay.extend(random_transitions(64, ("track", "car")).exclude("index"))
    >>> updater = Updater(make_srl_model(("track", "car")), "alt", terms=["slowness", "diversity"])
    >>> metrics = updater.run(replay, num_updates=2, batch_size=16)
    >>> updater.num_updates, sorted(k for k in metrics if k.startswith("loss"))  # 2 SRL + 2 RL
    (4, ['loss_diversity', 'loss_qfix', 'loss_rl', 'loss_slowness'])
    """

    def __init__(
        self,
        model: SRLModel,
        method: str,
        *,
        terms: Sequence[str] = (),
        probe: Iterable[str] = (),
        coefs: Mapping[str, float] | None = None,
        srl_coef: float = 0.5,
        qfix_coef: float = 1.0,
        qfix_actions: str = "all",
        gamma: float = 0.95,
        lr: float = 3e-4,
        betas: tuple[float, float] = (0.9, 0.999),
        max_grad_norm: float | None = None,
        target_update_interval: int = 500,
        alt_phase_updates: int = 256,
        trainable: str = "all",
        reward_scale: float = 1.0,
        compile: bool = False,
        precision: str = "fp32",
    ) -> None:
        super().__init__(
            method,
            has_srl_terms=bool(terms),
            reward_scale=reward_scale,
            max_grad_norm=max_grad_norm,
            compile=compile,
        )
        if trainable not in ("all", "q_head"):
            raise ValueError(f"trainable must be 'all' or 'q_head', got {trainable!r}")
        for name, value, low in (
            ("target_update_interval", target_update_interval, 1),
            ("alt_phase_updates", alt_phase_updates, 1),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
        if qfix_actions not in QFIX_ACTIONS:
            raise ValueError(f"qfix_actions must be one of {QFIX_ACTIONS}, got {qfix_actions!r}")
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        if qfix_coef < 0 or srl_coef < 0:
            raise ValueError(f"srl_coef and qfix_coef must be >= 0, got {srl_coef}, {qfix_coef}")
        self.model = model
        self._settings = dict(
            terms=tuple(terms),
            probe=tuple(probe),
            coefs=coefs,
            srl_coef=srl_coef,
            qfix_coef=qfix_coef,
            qfix_actions=qfix_actions,
            gamma=gamma,
            lr=lr,
            betas=betas,
            max_grad_norm=max_grad_norm,
            target_update_interval=target_update_interval,
            alt_phase_updates=alt_phase_updates,
            trainable=trainable,
            reward_scale=reward_scale,
            compile=compile,
            precision=precision,
        )
        self.alt_phase_updates = alt_phase_updates
        self.dqn = make_dqn_loss(model, gamma=gamma)
        self.target_updater = HardUpdate(
            self.dqn, value_network_update_interval=target_update_interval
        )
        srl_terms = make_srl_terms(model, terms, probe=probe) if terms else {}
        encoder = model.transition_encoder
        # The RL term alone (rl, the RL phase of alt): SRLLoss hands the batch on unembedded and
        # the DQN loss encodes s_t; the TD target encodes next observations with the target
        # encoder, so no gradient leaks through ("next", "embedding").
        self.rl_loss = SRLLoss(encoder, {}, rl_loss=self.dqn)
        self.sim_loss = SRLLoss(
            encoder, srl_terms, coefs=coefs, srl_coef=srl_coef, rl_loss=self.dqn
        )
        self.qfix = QFixLoss(
            reading_embedding(model.q_network), taken_action_only=qfix_actions == "taken"
        )
        self.srl_phase_loss = SRLLoss(
            encoder,
            srl_terms,
            coefs=coefs,
            srl_coef=srl_coef,
            qfix=self.qfix,
            qfix_coef=qfix_coef,
        )
        # Pre-training on the SRL terms alone: c_SRL only trades SRL against RL, so it is 1 here.
        self.srl_only_loss = (
            SRLLoss(encoder, srl_terms, coefs=coefs, srl_coef=1.0) if srl_terms else None
        )
        if trainable == "q_head":
            for parameter in model.encoder.parameters():
                parameter.requires_grad_(False)
        parameters = [
            p
            for p in unique_parameters(self.sim_loss, self.srl_phase_loss, self.rl_loss)
            if p.requires_grad
        ]
        self.optimizer = torch.optim.Adam(parameters, lr=lr, betas=betas, foreach=True)
        self.precision = precision

    # -- state ------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            # DQNLoss holds the target encoder + Q head as target_value_network_params.
            "dqn": self.dqn.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "coefs": self.sim_loss.coefs(),
            "srl_coef": float(self.sim_loss.srl_coef),
            "qfix_coef": float(self.srl_phase_loss.qfix_coef),
            "target_updater_counter": self.target_updater.counter,
            "num_updates": self.num_updates,
            **self.dynamic_state(),
        }

    def load_state_dict(self, state: Mapping) -> None:
        self.model.load_state_dict(state["model"])
        self.dqn.load_state_dict(state["dqn"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.set_coefs(state["coefs"], qfix_coef=state["qfix_coef"])
        self.sim_loss.srl_coef = self.srl_phase_loss.srl_coef = state["srl_coef"]
        self.target_updater.counter = state["target_updater_counter"]
        self.num_updates = state["num_updates"]
        self.load_dynamic_state(state)

    def set_coefs(self, coefs: Mapping[str, float], *, qfix_coef: float | None = None) -> None:
        """Set c_i on every composite loss (they share the terms, not the coefficient buffers)."""
        for loss in (self.sim_loss, self.srl_phase_loss, self.srl_only_loss):
            if coefs and loss is not None:
                loss.set_coefs(**coefs)
        if qfix_coef is not None:
            self.srl_phase_loss.qfix_coef = float(qfix_coef)

    def replica(self) -> Updater:
        """A fresh updater of the same method and coefficients on a deep copy of the model.

        The copy shares nothing with this one, so probing it (calibration) leaves this agent
        untouched. Its optimiser state starts empty.
        """
        clone = type(self)(copy.deepcopy(self.model), self.method, **self._settings)
        clone.set_coefs(self.sim_loss.coefs(), qfix_coef=float(self.srl_phase_loss.qfix_coef))
        clone.dqn.load_state_dict(self.dqn.state_dict())
        return clone

    # -- updates ------------------------------------------------------------------------------
    def _losses(self, loss_module: SRLLoss, batch: TensorDictBase) -> TensorDictBase:
        if self.precision == "bf16":
            with bf16_convolutions():
                return super()._losses(loss_module, batch)
        return super()._losses(loss_module, batch)

    def rl_phase(self, batches: Sequence[TensorDictBase], metrics: dict) -> None:
        for batch in batches:
            self.step(self.rl_loss, batch, metrics)
            self.target_updater.step()

    def srl_phase(self, experiences: TensorDictBase, batch_size: int, metrics: dict) -> list:
        """Snapshot Q^i on ``experiences``, then one eq. (10) update per batch of them.

        Returns the batches, for the RL phase that follows on the same experiences.
        """
        self.qfix.snapshot_(experiences)
        batches = list(experiences.split(batch_size))
        for batch in batches:
            self.step(self.srl_phase_loss, batch, metrics)
        return batches


def calibrate_qfix_coef(
    updater: Updater, experiences: TensorDictBase, batch_size: int
) -> tuple[float, float, float]:
    """c_Qfix such that its embedding-gradient 2-norm is similar to the RL term's (§V).

    Right after a snapshot L_Qfix and its gradient are zero, so the norm is measured where it
    matters: on a copy of the agent, after one SRL phase on ``experiences`` without Q-fix (the
    drift Q-fix has to counter). The real agent is untouched. Returns (c_Qfix, ||dL_RL/ds||,
    ||dL_Qfix/ds||), the norms averaged over the phase's batches.
    """
    probe = updater.replica()
    probe.set_coefs({}, qfix_coef=0.0)
    batches = probe.srl_phase(experiences, batch_size, defaultdict(list))
    rl_norm = qfix_norm = 0.0
    for batch in batches:
        td = batch.copy()
        probe.model.transition_encoder(td)
        embeddings = [td.get(k) for k in probe.model.transition_encoder.out_keys]
        # Both read the embeddings td holds: differentiated through them.
        rl_loss = sum_losses(probe.dqn(td.copy()))
        qfix_loss = sum_losses(probe.qfix(td))
        rl_norm += embedding_gradient_norm(rl_loss, embeddings)
        qfix_norm += embedding_gradient_norm(qfix_loss, embeddings)
    if qfix_norm == 0.0:
        raise ValueError("the SRL phase left the Q-values unchanged: cannot calibrate c_Qfix")
    return rl_norm / qfix_norm, rl_norm / len(batches), qfix_norm / len(batches)
