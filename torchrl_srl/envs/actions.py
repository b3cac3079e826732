"""The two action interfaces of both backends, and their validation at the env boundary.

- ``"discrete"`` (the default): the paper's six actions (appendix, "Reinforcement learning"), an
  index into :data:`ACTION_TABLE`.
- ``"continuous"``: the controls TORCS itself takes, ``(steering, acceleration/brake)`` in
  [-1, 1] each (:data:`CONTROL_LOW`, :data:`CONTROL_HIGH`), for agents such as SAC.
"""

from __future__ import annotations

import torch

#: (steering, acceleration/brake) per action index. Steering is in [-1, 1] with TORCS's sign
#: (positive steers left); acceleration/brake is in [-1, 1], positive opens the throttle and
#: negative brakes.
ACTION_TABLE: tuple[tuple[float, float], ...] = (
    (-0.5, 0.2),
    (0.5, 0.2),
    (-0.2, 0.4),
    (0.2, 0.4),
    (0.0, 0.6),
    (0.0, -0.8),
)
NUM_ACTIONS = len(ACTION_TABLE)
#: ``actions=`` of both backends.
ACTION_MODES: tuple[str, ...] = ("discrete", "continuous")
#: The continuous action: one entry per control, in this order (the columns of ACTION_TABLE).
CONTROL_NAMES: tuple[str, ...] = ("steer", "accel_brake")
NUM_CONTROLS = len(CONTROL_NAMES)
CONTROL_LOW, CONTROL_HIGH = -1.0, 1.0

_TABLES: dict[torch.device, torch.Tensor] = {}


def action_table(device: torch.device | str | None = None) -> torch.Tensor:
    """The action table as a float32 tensor of shape (NUM_ACTIONS, 2), cached per device."""
    device = torch.device(device if device is not None else "cpu")
    table = _TABLES.get(device)
    if table is None:
        table = _TABLES[device] = torch.tensor(ACTION_TABLE, dtype=torch.float32, device=device)
    return table


def step_action(tensordict) -> torch.Tensor:
    """The ``action`` entry of a step's tensordict; ``ValueError`` naming its keys when absent."""
    action = tensordict.get("action", None)
    if action is None:
        raise ValueError(
            f"a step needs an 'action' entry of indices in [0, {NUM_ACTIONS}), the tensordict has "
            f"only {sorted(str(key) for key in tensordict.keys())}"
        )
    return action


def validate_action(
    action: torch.Tensor, batch_shape: torch.Size | tuple[int, ...], check_range: bool = True
) -> torch.Tensor:
    """Check an action index tensor at the env boundary and return it as int64 of ``batch_shape``.

    Accepts integer indices of shape ``batch_shape`` (TorchRL's ``Categorical``) or
    ``(*batch_shape, 1)``. Raises ``ValueError`` naming the bad value otherwise; one-hot actions are
    rejected with a hint, since silently taking an argmax could hide a policy bug.
    ``check_range=False`` leaves out the range check (a few tensor operations and a device
    sync), for a caller whose next use of the indices fails on one out of range and then calls
    this again with the check, for its error.
    """
    batch_shape = torch.Size(batch_shape)
    if not isinstance(action, torch.Tensor):
        raise ValueError(f"action must be a torch.Tensor of indices, got {type(action).__name__}")
    if action.dtype.is_floating_point or action.dtype == torch.bool or action.is_complex():
        raise ValueError(
            f"action must hold integer indices in [0, {NUM_ACTIONS}), got dtype {action.dtype}"
            " (one-hot actions: take .argmax(-1) in the policy)"
        )
    if action.shape != batch_shape:
        if action.shape == (*batch_shape, 1):
            action = action.squeeze(-1)
        else:
            raise ValueError(
                f"action must have shape {tuple(batch_shape)} (one index per car), "
                f"got shape {tuple(action.shape)}"
            )
    if not check_range:
        return action.long()
    bad = (action < 0) | (action >= NUM_ACTIONS)
    if bad.any():
        raise ValueError(
            f"action index out of range: {action[bad].flatten()[:8].tolist()} "
            f"(expected integers in [0, {NUM_ACTIONS}))"
        )
    return action.long()


def decode_action(action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Map validated indices to ``(steer, accel_brake)`` float tensors of the indices' shape."""
    controls = action_table(action.device)[action]
    return controls[..., 0], controls[..., 1]


def validate_action_mode(actions: str) -> str:
    if actions not in ACTION_MODES:
        raise ValueError(f"actions must be one of {ACTION_MODES}, got {actions!r}")
    return actions


def validate_controls(
    action: torch.Tensor, batch_shape: torch.Size | tuple[int, ...]
) -> tuple[torch.Tensor, torch.Tensor]:
    """Check a continuous action at the env boundary; return ``(steer, accel_brake)``.

    Accepts a float tensor of shape ``(*batch_shape, 2)`` with finite entries in [-1, 1] (TORCS
    clamps its controls to that range too; an action outside it is a policy bug, not a
    control). Raises ``ValueError`` naming the bad value otherwise.
    """
    expected = (*torch.Size(batch_shape), NUM_CONTROLS)
    if not isinstance(action, torch.Tensor) or not action.dtype.is_floating_point:
        what = action.dtype if isinstance(action, torch.Tensor) else type(action).__name__
        raise ValueError(
            f"a continuous action must be a float tensor {CONTROL_NAMES} of shape {expected}, "
            f"got {what}"
        )
    if action.shape != expected:
        raise ValueError(
            f"a continuous action must have shape {expected} {CONTROL_NAMES}, "
            f"got shape {tuple(action.shape)}"
        )
    bad = ~((action >= CONTROL_LOW) & (action <= CONTROL_HIGH))  # NaN is bad too
    if bad.any():
        raise ValueError(
            f"continuous action out of [{CONTROL_LOW}, {CONTROL_HIGH}]: "
            f"{action[bad].flatten()[:8].tolist()}"
        )
    return action[..., 0], action[..., 1]
