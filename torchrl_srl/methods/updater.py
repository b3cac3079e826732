"""The integration methods of §III, one updater class each, over one shared model and optimiser.

- ``rl`` (:class:`RLUpdater`): one double-DQN step per batch on eq. (2).
- ``sim`` (:class:`SimUpdater`): one optimiser step per batch on eq. (9):
  L_RL + c_SRL sum_i c_i L_SRL_i.
- ``alt`` (:class:`AltUpdater`): pre-draw the batches of a phase, snapshot their Q-values (Q^i),
  run the SRL phase on eq. (10): c_Qfix L_Qfix + c_SRL sum_i c_i L_SRL_i, then the same number
  of RL updates on eq. (2) with the same batches. ``c_Qfix = 0`` is the paper's "alt without
  Q-fix".
- ``srl`` (:class:`SRLUpdater`) / ``srl_rl`` (:class:`SimUpdater`): updates on the SRL terms
  alone, or on eq. (9), for pre-training on a fixed dataset (§V "Pre-training").

Each class builds the losses its updates step on and runs them in :meth:`~Updater.update`, in
the order the method takes them; :data:`~torchrl_srl.methods.registry.METHODS` names the class
of each method, and ``Updater(model, method, ...)`` builds that class.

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

from torchrl_srl.methods.base import METHODS, BaseUpdater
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
    """What the paper's methods share: the double-DQN loss (eq. 2) with its target updater, the
    SRL terms, and the one Adam optimiser over the losses a method steps on.

    ``Updater(model, method, ...)`` builds the subclass the method's registry entry names
    (:class:`RLUpdater`, :class:`SimUpdater`, :class:`AltUpdater`, :class:`SRLUpdater`); each
    builds only the losses its updates use (:meth:`_build_losses`) and takes them in
    :meth:`update`. All take the same settings, so that one config builds any of them.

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
    >>> type(updater).__name__
    'AltUpdater'
    >>> metrics = updater.run(replay, num_updates=2, batch_size=16)
    >>> updater.num_updates, sorted(k for k in metrics if k.startswith("loss"))  # 2 SRL + 2 RL
    (4, ['loss_diversity', 'loss_qfix', 'loss_rl', 'loss_slowness'])
    """

    def __new__(cls, *args, **kwargs) -> Updater:
        # Updater(model, method, ...): the class the method's registry entry names. (A class
        # that does not run the method is refused by BaseUpdater.__init__, naming the one that
        # does.) Without arguments (copy, pickle) the class itself.
        method = args[1] if len(args) > 1 else kwargs.get("method")
        if cls is Updater and method is not None:
            runs = METHODS.get(method).updater
            cls = runs if issubclass(runs, Updater) else cls
        return super().__new__(cls)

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
        torchrl_fast_paths: bool = True,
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
            torchrl_fast_paths=torchrl_fast_paths,
        )
        self.alt_phase_updates = alt_phase_updates
        self.precision = precision
        self.torchrl_fast_paths = torchrl_fast_paths
        # c_SRL and c_Qfix as built (and c_Qfix as set_coefs sets it, for a method without
        # Q-fix); the losses hold them as buffers (srl_coef, qfix_coef read those).
        self._srl_coef, self._qfix_coef = float(srl_coef), float(qfix_coef)
        self.dqn = make_dqn_loss(model, gamma=gamma, torchrl_fast_paths=torchrl_fast_paths)
        self.target_updater = HardUpdate(
            self.dqn, value_network_update_interval=target_update_interval
        )
        srl_terms = make_srl_terms(model, terms, probe=probe) if terms else {}
        #: the losses this method steps on (or calibrates on), in the optimiser's order
        self.compositions = self._build_losses(srl_terms, coefs=coefs, qfix_actions=qfix_actions)
        if trainable == "q_head":
            for parameter in model.encoder.parameters():
                parameter.requires_grad_(False)
        parameters = [p for p in unique_parameters(*self.compositions) if p.requires_grad]
        self.optimizer = torch.optim.Adam(parameters, lr=lr, betas=betas, foreach=True)

    def _build_losses(
        self, srl_terms: Mapping, *, coefs: Mapping[str, float] | None, qfix_actions: str
    ) -> tuple[SRLLoss, ...]:
        """Build this method's losses as attributes; return them, the optimiser's order."""
        raise NotImplementedError(f"{type(self).__name__} builds no losses")

    def _composition(self, srl_terms: Mapping, coefs, **kwargs) -> SRLLoss:
        """An :class:`SRLLoss` on the model's transition encoder with this updater's c_i and
        c_SRL (``kwargs``: its RL term or Q-fix, or another c_SRL)."""
        kwargs.setdefault("srl_coef", self._srl_coef)
        return SRLLoss(self.model.transition_encoder, srl_terms, coefs=coefs, **kwargs)

    # -- state ------------------------------------------------------------------------------
    def coefs(self) -> dict[str, float]:
        """c_i per term (every composition holds the same)."""
        return next((loss.coefs() for loss in self.compositions if loss.terms), {})

    @property
    def srl_coef(self) -> float:
        """c_SRL, as the losses with SRL terms hold it (a schedule may change it there)."""
        weighed = [loss.srl_coef for loss in self._weighing_srl()]
        return float(weighed[0]) if weighed else self._srl_coef

    @property
    def qfix_coef(self) -> float:
        """c_Qfix, as the loss with Q-fix holds it (or as last set, without one)."""
        held = [loss.qfix_coef for loss in self.compositions if loss.qfix is not None]
        return float(held[0]) if held else self._qfix_coef

    def _weighing_srl(self) -> list[SRLLoss]:
        # c_SRL trades SRL against RL (or Q-fix): pre-training's SRL terms alone keep c_SRL = 1.
        return [
            loss
            for loss in self.compositions
            if loss.terms and (loss.rl_loss is not None or loss.qfix is not None)
        ]

    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            # DQNLoss holds the target encoder + Q head as target_value_network_params.
            "dqn": self.dqn.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "coefs": self.coefs(),
            "srl_coef": self.srl_coef,
            "qfix_coef": self.qfix_coef,
            "target_updater_counter": self.target_updater.counter,
            "num_updates": self.num_updates,
            **self.dynamic_state(),
        }

    def load_state_dict(self, state: Mapping) -> None:
        self.model.load_state_dict(state["model"])
        self.dqn.load_state_dict(state["dqn"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.set_coefs(state["coefs"], qfix_coef=state["qfix_coef"])
        self._srl_coef = float(state["srl_coef"])
        for loss in self._weighing_srl():
            loss.srl_coef = self._srl_coef
        self.target_updater.counter = state["target_updater_counter"]
        self.num_updates = state["num_updates"]
        self.load_dynamic_state(state)

    def set_coefs(self, coefs: Mapping[str, float], *, qfix_coef: float | None = None) -> None:
        """Set c_i on every composite loss (they share the terms, not the coefficient buffers)."""
        for loss in self.compositions:
            if coefs and loss.terms:
                loss.set_coefs(**coefs)
        if qfix_coef is not None:
            self._qfix_coef = float(qfix_coef)
            for loss in self.compositions:
                if loss.qfix is not None:
                    loss.qfix_coef = self._qfix_coef

    def replica(self) -> Updater:
        """A fresh updater of the same method and coefficients on a deep copy of the model.

        The copy shares nothing with this one, so probing it (calibration) leaves this agent
        untouched. Its optimiser state starts empty.
        """
        clone = type(self)(copy.deepcopy(self.model), self.method, **self._settings)
        clone.set_coefs(self.coefs(), qfix_coef=self.qfix_coef)
        clone.dqn.load_state_dict(self.dqn.state_dict())
        return clone

    # -- updates ------------------------------------------------------------------------------
    def _losses(self, loss_module: SRLLoss, batch: TensorDictBase) -> TensorDictBase:
        if self.precision == "bf16":
            with bf16_convolutions():
                return super()._losses(loss_module, batch)
        return super()._losses(loss_module, batch)

    def rl_step(self, batch: TensorDictBase, metrics: dict) -> None:
        """One step on eq. (2) (``self.rl_loss``), then the target updater's."""
        self.step(self.rl_loss, batch, metrics)
        self.target_updater.step()


class RLUpdater(Updater):
    """``rl``: one double-DQN step per batch on eq. (2); the SRL terms, if given, stay unused.

    ``sim_loss`` is the same loss: eq. (9) without SRL terms is eq. (2).
    """

    def _build_losses(self, srl_terms, *, coefs, qfix_actions) -> tuple[SRLLoss, ...]:
        # SRLLoss hands the batch on unembedded and the DQN loss encodes s_t; the TD target
        # encodes next observations with the target encoder, so no gradient leaks through
        # ("next", "embedding").
        self.rl_loss = self.sim_loss = self._composition({}, None, rl_loss=self.dqn)
        return (self.rl_loss,)

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        for _ in range(num_updates):
            self.rl_step(self.sample(replay_buffer, batch_size), metrics)


class SimUpdater(Updater):
    """``sim`` (and the pre-training objective ``srl_rl``): one step per batch on eq. (9), the
    target network following."""

    def _build_losses(self, srl_terms, *, coefs, qfix_actions) -> tuple[SRLLoss, ...]:
        self.sim_loss = self._composition(srl_terms, coefs, rl_loss=self.dqn)
        return (self.sim_loss,)

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        for _ in range(num_updates):
            self.step(self.sim_loss, self.sample(replay_buffer, batch_size), metrics)
            self.target_updater.step()


class AltUpdater(Updater):
    """``alt`` (§III-B): SRL phases with Q-fix (eq. 10) alternating with RL phases (eq. 2).

    A phase pre-draws the experiences of its updates, snapshots their Q-values, runs one eq. (10)
    update per batch of them and then one RL update per same batch. A phase holds at most
    ``alt_phase_updates`` updates, so the pre-drawn experiences stay bounded in memory.
    ``sim_loss`` (eq. 9) is not stepped on: the c_i are calibrated on it, against the RL term.
    """

    def _build_losses(self, srl_terms, *, coefs, qfix_actions) -> tuple[SRLLoss, ...]:
        self.sim_loss = self._composition(srl_terms, coefs, rl_loss=self.dqn)
        # Q-fix reads the embedding the SRL phase's loss wrote into each batch.
        self.qfix = QFixLoss(
            reading_embedding(self.model.q_network), taken_action_only=qfix_actions == "taken"
        )
        self.srl_phase_loss = self._composition(
            srl_terms, coefs, qfix=self.qfix, qfix_coef=self._qfix_coef
        )
        self.rl_loss = self._composition({}, None, rl_loss=self.dqn)
        return (self.sim_loss, self.srl_phase_loss, self.rl_loss)

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        """``num_updates`` SRL updates and as many RL updates, in phases."""
        remaining = num_updates
        while remaining > 0:
            phase = min(remaining, self.alt_phase_updates)
            experiences = self.sample(replay_buffer, phase * batch_size)
            batches = self.srl_phase(experiences, batch_size, metrics)
            self.rl_phase(batches, metrics)
            remaining -= phase

    def srl_phase(self, experiences: TensorDictBase, batch_size: int, metrics: dict) -> list:
        """Snapshot Q^i on ``experiences``, then one eq. (10) update per batch of them.

        Returns the batches, for the RL phase that follows on the same experiences.
        """
        self.qfix.snapshot_(experiences)
        batches = list(experiences.split(batch_size))
        for batch in batches:
            self.step(self.srl_phase_loss, batch, metrics)
        return batches

    def rl_phase(self, batches: Sequence[TensorDictBase], metrics: dict) -> None:
        for batch in batches:
            self.rl_step(batch, metrics)


class SRLUpdater(Updater):
    """``srl`` (pre-training): one step per batch on the SRL terms alone; the target network
    stays where it is (no RL update)."""

    def _build_losses(self, srl_terms, *, coefs, qfix_actions) -> tuple[SRLLoss, ...]:
        # c_SRL only trades SRL against RL, so it is 1 here.
        self.srl_only_loss = self._composition(srl_terms, coefs, srl_coef=1.0)
        return (self.srl_only_loss,)

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        for _ in range(num_updates):
            self.step(self.srl_only_loss, self.sample(replay_buffer, batch_size), metrics)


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
