"""A robot's joint limits and link inertias: the values beyond its geometry, in SI units."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from weldopt.core.arrays import readonly
from weldopt.core.tolerances import LIMIT_SLACK
from weldopt.errors import RobotFileError

__all__ = ["JointLimits", "LinkInertia", "DEFAULT_LIMITS"]

DEFAULT_LIMITS = {
    "velocity": 2.0,
    "acceleration": 10.0,
    "jerk": 100.0,
    "effort": 100.0,
}
"""Generic limits used when a robot is built without them: [rad/s], [rad/s^2], [rad/s^3], [N m].
Positions default to ``[-pi, pi]``."""


def _frozen(a: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.shape != shape:
        raise RobotFileError(None, name, f"expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotFileError(None, name, "non-finite value")
    return readonly(arr)


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, each an array of shape ``(n,)`` in SI units.

    Attributes:
        position_lower: Lower position limit [rad].
        position_upper: Upper position limit [rad].
        velocity: Velocity limit, symmetric [rad/s].
        acceleration: Acceleration limit, symmetric [rad/s^2].
        jerk: Jerk limit, symmetric [rad/s^3].
        effort: Torque limit, symmetric [N m].
    """

    position_lower: np.ndarray
    position_upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    effort: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.position_lower)[0] if np.ndim(self.position_lower) == 1 else -1
        if n < 1:
            raise RobotFileError(None, "limits.position_lower", "expected a 1-D array")
        for name in (
            "position_lower",
            "position_upper",
            "velocity",
            "acceleration",
            "jerk",
            "effort",
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name), (n,), f"limits.{name}"))
        for j in range(n):
            if not self.position_lower[j] < self.position_upper[j]:
                raise RobotFileError(
                    None,
                    f"joint[{j}].position",
                    f"lower {self.position_lower[j]:g} must be < upper {self.position_upper[j]:g}",
                )
        for name in ("velocity", "acceleration", "jerk", "effort"):
            arr = getattr(self, name)
            if np.any(arr <= 0.0):
                j = int(np.flatnonzero(arr <= 0.0)[0])
                raise RobotFileError(None, f"joint[{j}].{name}", f"must be > 0, got {arr[j]:g}")

    @classmethod
    def default(cls, n: int = 6) -> JointLimits:
        """Generic limits: ``[-pi, pi]`` and :data:`DEFAULT_LIMITS`."""
        return cls(
            position_lower=np.full(n, -math.pi),
            position_upper=np.full(n, math.pi),
            **{k: np.full(n, v) for k, v in DEFAULT_LIMITS.items()},
        )

    def within_position(self, q: np.ndarray, tol: float = LIMIT_SLACK) -> np.ndarray:
        """Mask of configurations inside the position limits.

        Args:
            q: ``(..., n)`` joint positions [rad].
            tol: Slack [rad].

        Returns:
            ``(...)`` boolean mask.
        """
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.position_lower - tol) & (q <= self.position_upper + tol), axis=-1)


@dataclass(frozen=True)
class LinkInertia:
    """Inertial parameters of the body moved by one joint, expressed in that joint's frame.

    Attributes:
        mass: [kg], > 0.
        com: Centre of mass in the joint frame ``(3,)`` [m].
        inertia: Rotational inertia about the centre of mass, axes of the joint frame,
            ``(3, 3)`` symmetric positive definite [kg m^2].
        assumed: The robot gives no inertia for this link: this is the placeholder
            (:meth:`placeholder`), and torques computed with it are assumptions.
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-3)
    assumed: bool = False

    @classmethod
    def placeholder(cls) -> LinkInertia:
        """The inertia of a link the robot gives none for: 1 kg at the joint origin, flagged."""
        return cls(1.0, assumed=True)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass > 0.0):
            raise RobotFileError(None, "mass", f"must be a finite number > 0, got {self.mass!r}")
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _frozen(self.com, (3,), "com"))
        inertia = np.array(self.inertia, dtype=float)
        if inertia.shape == (6,):  # Ixx, Iyy, Izz, Ixy, Ixz, Iyz
            ixx, iyy, izz, ixy, ixz, iyz = inertia
            inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        inertia = _frozen(inertia, (3, 3), "inertia")
        if np.abs(inertia - inertia.T).max() > 1e-12:
            raise RobotFileError(None, "inertia", "must be symmetric")
        if np.linalg.eigvalsh(inertia).min() <= 0.0:
            raise RobotFileError(None, "inertia", "must be positive definite")
        object.__setattr__(self, "inertia", inertia)
