"""Controller gains: one value per joint, checked where they are made."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.errors import ConfigError

__all__ = ["N_JOINTS", "Gains", "joint_vector"]

N_JOINTS = 6


def _show(value: Any) -> str:
    """``repr`` on one line (numpy arrays print over several)."""
    return " ".join(repr(value).split())


def joint_vector(name: str, value: Any, *, strict: bool, owner: str = "Gains") -> tuple[float, ...]:
    """A scalar or 6 numbers, finite and positive (``strict``) or non-negative, as a 6-tuple; a
    ``ConfigError`` naming ``owner.name``, the value and what was expected otherwise."""
    ok = not isinstance(value, (str, bool)) and not (
        isinstance(value, (list, tuple)) and any(isinstance(v, bool) for v in value)
    )
    try:
        arr = np.asarray(value, dtype=float) if ok else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim > 1 or arr.size not in (1, N_JOINTS) or (arr.ndim == 1 and arr.size == 1):
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected a scalar or {N_JOINTS} numbers")
    arr = np.broadcast_to(arr, (N_JOINTS,))
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected finite numbers")
    if (strict and np.any(arr <= 0)) or np.any(arr < 0):
        kind = "positive" if strict else "non-negative"
        raise ConfigError(f"{owner}.{name} = {_show(value)}: expected {kind} numbers")
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class Gains:
    """Controller gains, each a scalar or one value per joint (stored as 6-tuples).

    ``lam`` Lambda of ``r = Lambda e + ed`` (1/s, > 0); ``gamma`` Gamma, switching gain (rad/s^2,
    >= 0); ``layer_width`` Phi, the boundary layer's half-width on ``r`` (rad/s, > 0); ``kp`` (1/s^2
    for ``ct``, N m/rad for ``pd``, >= 0) and ``kd`` (1/s for ``ct``, N m s/rad for ``pd``, >= 0).
    With a boundary layer, ``|r_i| <= Phi_i`` for good implies ``|e_i| <= Phi_i / Lambda_i``.
    """

    lam: Any = 20.0
    gamma: Any = 10.0
    layer_width: Any = 0.1
    kp: Any = 400.0
    kd: Any = 40.0

    def __post_init__(self) -> None:
        for name, strict in (("lam", True), ("gamma", False), ("layer_width", True), ("kp", False), ("kd", False)):
            object.__setattr__(self, name, joint_vector(name, getattr(self, name), strict=strict))

    def vector(self, name: str) -> np.ndarray:
        """The named gain as an array of shape (6,)."""
        return np.array(getattr(self, name))

    def error_bound(self) -> np.ndarray:
        """``Phi_i / Lambda_i`` (rad): the bound on ``|e_i|`` once ``|r_i| <= Phi_i`` holds."""
        return self.vector("layer_width") / self.vector("lam")
