"""``sac``: TorchRL's ``SACLoss`` (as :class:`~torchrl_srl.objectives.sac.EmbeddingSACLoss`)
with the SRL terms added as in ``sim`` (eq. 9).

    L = L_SAC + c_SRL (c_1 L_SRL_1 + ... + c_n L_SRL_n),   L_SAC = L_actor + L_Q + L_alpha

one optimiser step per batch, through :class:`~torchrl_srl.objectives.SRLLoss`: the batch is
embedded once, the critics and the actor read ``embedding`` / ``("next", "embedding")``, and the
SRL terms read the same embeddings. No SRL terms is plain SAC (on the same encoder).

The TD target (SACLoss's ``_compute_target_v2``) runs the actor on the next embedding and the
target critics on it under ``torch.no_grad()``: no gradient reaches the encoder through the next
embedding by the RL term. The next embedding comes from the online encoder (SACLoss keeps target
copies of the critics only, the encoder being outside them), i.e. the critics' targets move
with the representation, softly tracked through the target critics (Polyak averaging, ``tau``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import torch
from torchrl.objectives import SoftUpdate

from torchrl_srl.methods.base import BaseUpdater
from torchrl_srl.modules.actor_critic import SACModel
from torchrl_srl.objectives import SRLLoss, make_srl_terms, unique_parameters
from torchrl_srl.objectives.sac import EmbeddingSACLoss


class SACUpdater(BaseUpdater):
    """Owns the SAC loss with its target critics, the SRL terms and the one Adam optimiser.

    The interface of :class:`~torchrl_srl.methods.Updater` that the training loop uses
    (``run``, ``sample``, ``sim_loss``, ``set_coefs``, ``num_updates``, ``state_dict``); its
    updates go through the same :meth:`~torchrl_srl.methods.base.BaseUpdater.step`.

    Args:
        model: the agent's :class:`~torchrl_srl.modules.actor_critic.SACModel`.
        method: a method registered for this class (``sac``).
        terms: SRL term names (``make_srl_terms``); ``probe``: those built probe-only.
        coefs: c_i per term; srl_coef: c_SRL.
        gamma: discount; tau: Polyak rate of the target critics; alpha_init: the initial
            entropy temperature (then learned towards the target entropy -dim(action)).
        lr, betas: Adam; max_grad_norm: optional clipping.
        reward_scale: the losses see ``("next", "reward")`` times this.
    """

    actions = "continuous"
    explores_by_policy = True  # SACModel's policy samples the actor's TanhNormal

    def __init__(
        self,
        model: SACModel,
        method: str = "sac",
        *,
        terms: Sequence[str] = (),
        probe: Iterable[str] = (),
        coefs: Mapping[str, float] | None = None,
        srl_coef: float = 0.5,
        gamma: float = 0.95,
        tau: float = 0.005,
        alpha_init: float = 1.0,
        lr: float = 3e-4,
        betas: tuple[float, float] = (0.9, 0.999),
        max_grad_norm: float | None = None,
        reward_scale: float = 1.0,
    ) -> None:
        if not 0.0 < tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {tau!r}")
        if not alpha_init > 0:
            raise ValueError(f"alpha_init must be > 0, got {alpha_init!r}")
        if srl_coef < 0:
            raise ValueError(f"srl_coef must be >= 0, got {srl_coef!r}")
        super().__init__(
            method,
            has_srl_terms=bool(terms),
            reward_scale=reward_scale,
            max_grad_norm=max_grad_norm,
            compile=False,  # not tried on SACLoss
        )
        self.model = model
        self.sac = EmbeddingSACLoss(
            model.actor,
            model.qvalue,
            num_qvalue_nets=2,
            loss_function="l2",
            alpha_init=alpha_init,
            action_spec=model.action_spec,
            embedding_key=model.encoder.out_keys[0],
        )
        self.sac.make_value_estimator(gamma=gamma)
        self.target_updater = SoftUpdate(self.sac, tau=tau)
        srl_terms = make_srl_terms(model, terms, probe=probe) if terms else {}
        self.sim_loss = SRLLoss(
            model.transition_encoder,
            srl_terms,
            coefs=coefs,
            srl_coef=srl_coef,
            rl_loss=self.sac,
        )
        self.optimizer = torch.optim.Adam(unique_parameters(self.sim_loss), lr=lr, betas=betas)

    def update(self, replay_buffer, num_updates: int, batch_size: int, metrics: dict) -> None:
        """One step per batch on SAC's loss with the SRL terms, the target critics following."""
        for _ in range(num_updates):
            self.step(self.sim_loss, self.sample(replay_buffer, batch_size), metrics)
            self.target_updater.step()

    # -- state ------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            # SACLoss holds the critics' copies, their targets and log(alpha).
            "sac": self.sac.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "coefs": self.sim_loss.coefs(),
            "num_updates": self.num_updates,
            **self.dynamic_state(),
        }

    def load_state_dict(self, state: Mapping) -> None:
        self.model.load_state_dict(state["model"])
        self.sac.load_state_dict(state["sac"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.set_coefs(state["coefs"])
        self.num_updates = state["num_updates"]
        self.load_dynamic_state(state)

    def set_coefs(self, coefs: Mapping[str, float], **_) -> None:
        """Set c_i (``qfix_coef``, which SAC has no use for, is accepted and ignored)."""
        if coefs:
            self.sim_loss.set_coefs(**coefs)
