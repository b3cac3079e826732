"""A training config checked where it enters: each bad value is one error naming the key, the
value and what is expected, before anything is built or collected."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from torchrl_srl._torchrl_private import FAST_PATHS_KEY
from torchrl_srl.envs.constants import IMAGE_SIZE, PIXELS_KEY
from torchrl_srl.methods.registry import METHODS
from torchrl_srl.methods.updater import QFIX_ACTIONS
from torchrl_srl.objectives.registry import SRL_TERMS
from torchrl_srl.training.factory import check_track


def validate_config(cfg: DictConfig) -> None:
    """Raise ``ValueError`` for the first bad value of ``cfg``."""
    method = METHODS.get(cfg.method, online=True)
    for key in (
        "total_steps",
        "threads",
        "model.embedding_dim",
        "env.num_envs",
        "env.frame_skip",
        "env.max_episode_steps",
        "buffer.capacity",
        "buffer.batch_size",
        "buffer.min_size",
        "eval.interval_steps",
        "eval.steps",
        "checkpoint.interval_steps",
        "rl.target_update_interval",
        "srl.alt_phase_updates",
    ):
        _expect(cfg, key, _is_int(_get(cfg, key)) and _get(cfg, key) >= 1, "a positive int")
    _expect(cfg, "seed", _is_int(cfg.seed) and cfg.seed >= 0, "a non-negative int")
    fast = cfg.get(FAST_PATHS_KEY, True)
    _expect(cfg, FAST_PATHS_KEY, isinstance(fast, bool), "true or false")
    samples = cfg.eval.diagnostics_samples
    if not _is_int(samples) or samples < 0:
        raise ValueError(f"eval.diagnostics_samples must be an int >= 0, got {samples!r}")
    _expect(
        cfg,
        "collector.init_random_steps",
        _is_int(cfg.collector.init_random_steps) and cfg.collector.init_random_steps >= 0,
        "a non-negative int",
    )
    shift = cfg.buffer.get("random_shift", 0)
    _expect(
        cfg,
        "buffer.random_shift",
        _is_int(shift) and 0 <= shift < IMAGE_SIZE // 2,
        f"an int in [0, {IMAGE_SIZE // 2}) (pixels of a {IMAGE_SIZE}x{IMAGE_SIZE} image)",
    )
    if shift and PIXELS_KEY not in cfg.env.modalities:
        raise ValueError(
            f"buffer.random_shift={shift} shifts the camera's pixels, but env.modalities="
            f"{list(cfg.env.modalities)} has no {PIXELS_KEY!r}: set buffer.random_shift=0"
        )
    for key in (
        "buffer.sample_reuse",
        "rl.reward_scale",
        "optim.lr",
        "checkpoint.interval_minutes",
        "env.grace_period_s",
    ):
        _expect(cfg, key, _is_number(_get(cfg, key)) and _get(cfg, key) > 0, "a positive number")
    for key in ("rl.epsilon", "eval.epsilon"):
        _expect(
            cfg, key, _is_number(_get(cfg, key)) and 0 <= _get(cfg, key) <= 1, "a number in [0, 1]"
        )
    # Eq. (2)'s discounted return must stay finite on the continuing task a lap is (an episode
    # ends only by failure or truncation, which bootstraps): gamma = 1 sums without bound.
    gamma = cfg.rl.gamma
    _expect(cfg, "rl.gamma", _is_number(gamma) and 0 <= gamma < 1, "a number in [0, 1)")
    _expect(
        cfg, "srl.srl_coef", _is_number(cfg.srl.srl_coef) and cfg.srl.srl_coef >= 0, "a number >= 0"
    )
    betas = OmegaConf.to_object(cfg.optim.betas) if OmegaConf.is_list(cfg.optim.betas) else None
    _expect(
        cfg,
        "optim.betas",
        betas is not None and len(betas) == 2 and all(_is_number(b) and 0 <= b < 1 for b in betas),
        "two numbers in [0, 1)",
    )
    norm = cfg.optim.max_grad_norm
    _expect(
        cfg,
        "optim.max_grad_norm",
        norm is None or (_is_number(norm) and norm > 0),
        "null or a positive number",
    )
    if cfg.buffer.min_size < cfg.buffer.batch_size:
        raise ValueError(
            f"buffer.min_size ({cfg.buffer.min_size}) must be >= buffer.batch_size "
            f"({cfg.buffer.batch_size})"
        )
    if cfg.buffer.capacity < cfg.buffer.min_size:
        raise ValueError(
            f"buffer.capacity ({cfg.buffer.capacity}) must be >= buffer.min_size "
            f"({cfg.buffer.min_size}): updates would never start"
        )
    if isinstance(cfg.srl.coefs, str) and cfg.srl.coefs not in ("auto", "dynamic"):
        raise ValueError(f"srl.coefs must be 'auto', 'dynamic' or a mapping, got {cfg.srl.coefs!r}")
    if isinstance(cfg.srl.qfix_coef, str) and cfg.srl.qfix_coef != "auto":
        raise ValueError(f"srl.qfix_coef must be 'auto' or a number, got {cfg.srl.qfix_coef!r}")
    dynamic = cfg.srl.get("dynamic")
    if dynamic is not None:
        for key in ("refresh_updates", "horizon_updates"):
            _expect(
                cfg,
                f"srl.dynamic.{key}",
                _is_int(dynamic[key]) and dynamic[key] >= 1,
                "a positive int",
            )
        if dynamic.horizon_updates < dynamic.refresh_updates:
            raise ValueError(
                f"srl.dynamic.horizon_updates ({dynamic.horizon_updates}) must be >= "
                f"srl.dynamic.refresh_updates ({dynamic.refresh_updates})"
            )
    qfix_actions = cfg.srl.get("qfix_actions", "all")
    if qfix_actions not in QFIX_ACTIONS:
        raise ValueError(f"srl.qfix_actions={qfix_actions!r}: expected one of {list(QFIX_ACTIONS)}")
    stray = [term for term in cfg.srl.probe if term not in cfg.srl.terms]
    if stray:
        raise ValueError(
            f"srl.probe={list(cfg.srl.probe)}: expected terms of srl.terms {list(cfg.srl.terms)}, "
            f"{stray} is not one"
        )
    _check_device(cfg.device)
    if cfg.init.fixed_representation and cfg.method != "rl":
        raise ValueError(
            f"init.fixed_representation=true trains only the Q head, which is method 'rl', "
            f"got method {cfg.method!r}"
        )
    wanted = method.updater.actions
    # Run directories saved before env.actions existed hold discrete-action runs.
    actions = cfg.env.get("actions", "discrete")
    if actions != wanted:
        raise ValueError(
            f"method {cfg.method!r} acts in {wanted} actions, got env.actions={actions!r}"
        )
    for name in cfg.srl.terms:
        SRL_TERMS.get(name, what="SRL term in srl.terms")
    for key in ("env.train_track", "env.test_tracks"):
        tracks = _get(cfg, key)
        for track in tracks if OmegaConf.is_list(tracks) else [tracks]:
            try:
                check_track(cfg.env.backend, track)
            except ValueError as err:
                raise ValueError(f"{key}: {err}") from None
    _check_paths(cfg)
    if cfg.env.train_track in cfg.env.test_tracks:
        raise ValueError(
            f"env.train_track {cfg.env.train_track!r} is also in env.test_tracks "
            f"{list(cfg.env.test_tracks)}: the protocol tests on tracks the agent never saw"
        )


def _check_paths(cfg: DictConfig) -> None:
    for key in ("run_dir", "resume"):
        path = cfg.get(key)
        if path is not None and Path(path).exists() and not Path(path).is_dir():
            raise ValueError(f"{key}={path!r} is a file: expected a run directory")
    model = cfg.init.model
    if model is not None:
        if not Path(model).is_file():
            raise ValueError(f"init.model={model!r}: no such file (expected a model's .pt)")
        if not zipfile.is_zipfile(model):  # torch.save's format
            raise ValueError(f"init.model={model!r} is not a file torch.save wrote")


def _check_device(name: Any) -> None:
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError):
        raise ValueError(
            f"device={name!r}: expected a torch device such as 'cpu' or 'cuda'"
        ) from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={name!r}: CUDA is not available on this machine (use device=cpu)")


def _get(cfg: DictConfig, key: str) -> Any:
    return OmegaConf.select(cfg, key)


def _expect(cfg: DictConfig, key: str, ok: bool, expected: str) -> None:
    if not ok:
        raise ValueError(f"{key}={_get(cfg, key)!r}: expected {expected}")


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
