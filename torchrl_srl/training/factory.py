"""Building the pieces a run wires together: environments (the registered backends) and exploration."""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torchrl.envs import EnvBase, SerialEnv
from torchrl.modules import EGreedyModule

from torchrl_srl.envs.constants import OBSERVATION_KEYS
from torchrl_srl.envs.fastpath import use_fast_paths
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.modules.model import tensor_q_network
from torchrl_srl.registry import Registry

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EnvSettings:
    """What a backend factory gets besides the track: the run's env settings."""

    num_envs: int
    pixels: bool
    frame_skip: int
    rules: TerminationRules
    device: str | torch.device
    runoff_m: float  # the stand-in's barrier; TORCS's tracks have walls of their own
    actions: str = "discrete"  # or "continuous": steering, acceleration/brake in [-1, 1]
    torchrl_fast_paths: bool = True  # False: EnvBase's own step and rollout


def make_procedural_env(track: str, settings: EnvSettings) -> EnvBase:
    """The stand-in: all ``num_envs`` cars batched in one env."""
    from torchrl_srl.envs.procedural import ProceduralRacingEnv

    env = ProceduralRacingEnv(
        track,
        batch_size=settings.num_envs,
        pixels=settings.pixels,
        device=settings.device,
        frame_skip=settings.frame_skip,
        rules=settings.rules,
        runoff_m=settings.runoff_m,
        actions=settings.actions,
    )
    return use_fast_paths(env, settings.torchrl_fast_paths)


def make_torcs_env(track: str, settings: EnvSettings) -> EnvBase:
    """Real TORCS: one simulator per car (a ``SerialEnv`` when ``num_envs > 1``), in GUI mode
    with ``pixels``."""
    from torchrl_srl.envs.torcs import TorcsEnv

    # With pixels TorcsEnv runs GUI TORCS on its own Xvfb (about 20x slower than console
    # mode); leave "pixels" out of env.modalities for the fast console backend.
    make_one = functools.partial(
        TorcsEnv,
        track,
        pixels=settings.pixels,
        frame_skip=settings.frame_skip,
        rules=settings.rules,
        device=settings.device,
        actions=settings.actions,
    )
    if not settings.torchrl_fast_paths:  # each car's env, also inside a SerialEnv
        make_one = functools.partial(_stock_paths, make_one)
    return make_one() if settings.num_envs == 1 else SerialEnv(settings.num_envs, make_one)


def _stock_paths(make: Callable[[], EnvBase]) -> EnvBase:
    return use_fast_paths(make(), False)


#: ``env.backend`` -> a factory ``(track, EnvSettings) -> EnvBase``.
ENV_BACKENDS: Registry[Callable[[str, EnvSettings], EnvBase]] = Registry("env backend")
ENV_BACKENDS.register("procedural", make_procedural_env)
ENV_BACKENDS.register("torcs", make_torcs_env)


def check_track(backend: str, track: str) -> None:
    """``ValueError`` naming the accepted tracks unless ``backend`` has ``track``; builds nothing."""
    ENV_BACKENDS.get(backend, what="env.backend")
    if backend == "procedural":
        from torchrl_srl.envs.procedural.track import check_track_name

        check_track_name(track)
    elif backend == "torcs":
        from torchrl_srl.envs.torcs.paths import TorcsNotInstalledError, load_install
        from torchrl_srl.envs.torcs.process import track_category

        try:
            install = load_install()
        except TorcsNotInstalledError as err:
            raise ValueError(f"env.backend='torcs': {err}") from None
        track_category(install, track)


def make_env(
    backend: str,
    track: str,
    *,
    num_envs: int = 1,
    modalities: tuple[str, ...] = OBSERVATION_KEYS,
    frame_skip: int,
    rules: TerminationRules,
    device: str | torch.device = "cpu",
    seed: int | None = None,
    runoff_m: float = 5.0,
    actions: str = "discrete",
    torchrl_fast_paths: bool = True,
) -> EnvBase:
    """``num_envs`` cars on ``track`` with the registered ``backend`` (:data:`ENV_BACKENDS`),
    observing ``pixels`` when the modalities include it; seeded when ``seed`` is given. ``actions``: ``"discrete"`` (the six actions) or
    ``"continuous"`` (steering, acceleration/brake). ``torchrl_fast_paths=False``: the
    env steps and rolls out with EnvBase's own methods (:func:`~torchrl_srl.envs.fastpath.use_fast_paths`)."""
    factory = ENV_BACKENDS.get(backend)
    if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"env.num_envs must be a positive int, got {num_envs!r}")
    settings = EnvSettings(
        num_envs,
        "pixels" in modalities,
        frame_skip,
        rules,
        device,
        runoff_m,
        actions,
        torchrl_fast_paths,
    )
    env = factory(track, settings)
    if seed is not None:
        env.set_seed(seed)
    return env


def available_modalities(env: EnvBase, wanted: tuple[str, ...]) -> tuple[str, ...]:
    """The modalities of ``wanted`` that ``env`` observes; names the missing ones in the log."""
    present = set(env.observation_spec.keys())
    kept = tuple(m for m in wanted if m in present)
    missing = [m for m in wanted if m not in present]
    if missing:
        log.warning(
            "env %s does not observe %s; the model uses %s", type(env).__name__, missing, kept
        )
    if not kept:
        raise ValueError(f"env observes none of the modalities {wanted} (it has {sorted(present)})")
    return kept


class EpsilonGreedyPolicy(TensorDictSequential):
    """``TensorDictSequential(q_network, EGreedyModule)`` whose Q-network pass runs on tensors
    where :func:`~torchrl_srl.modules.model.tensor_q_network` allows: the same entries with
    the same values and the same random draws (the ``EGreedyModule`` runs as it is), for less
    than the sequence's own dispatch at batch 1, which cost as much as the vector-only
    model's maths."""

    def __init__(self, q_network: TensorDictModuleBase, greedy: EGreedyModule) -> None:
        super().__init__(q_network, greedy)
        self.__dict__["_tensor_q"] = tensor_q_network(q_network)

    def forward(self, tensordict, tensordict_out=None, **kwargs):
        if self._tensor_q is None or tensordict_out is not None or kwargs:
            return super().forward(tensordict, tensordict_out, **kwargs)
        return self.module[1](self._tensor_q.act(tensordict))


def make_exploration_policy(
    q_network: TensorDictModuleBase, action_spec, epsilon: float
) -> TensorDictSequential:
    """Epsilon-greedy with a constant epsilon (the paper anneals nothing: 0.15 while training)."""
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon!r}")
    greedy = EGreedyModule(action_spec, eps_init=epsilon, eps_end=epsilon, annealing_num_steps=1)
    return EpsilonGreedyPolicy(q_network, greedy)
