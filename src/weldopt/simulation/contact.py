"""Torch-tip / workpiece-plane contact: the course's two spring-damper laws, as pure functions.

The penetration ``x_pen`` [m] is measured from the TCP along the plane's normal ``n`` (unit,
pointing out of the plate towards the torch): ``x_pen = offset(t) - (p_0_tcp - point) . n``,
positive when the TCP is behind the plate surface; ``v_pen`` [m/s] is its time derivative.
The laws (Simscape Multibody's contact library, as the course states them) give the normal
force ``F`` [N] the plate exerts on the torch, along ``+n``:

- ``linear``: ``F = k x + b v`` if ``x > 0`` and ``v > 0``; ``F = k x`` if ``x > 0`` and
  ``v <= 0`` (no damping while the penetration decreases); ``F = 0`` if ``x <= 0``;
- ``nonlinear``: the same with ``k x**e`` for the stiffness force and
  ``b v smoothstep(x / x_full)`` for the damping force, ``smoothstep(u) = 3u^2 - 2u^3``, ``u``
  clipped to ``[0, 1]``.

There is no tangential (friction) force. The force acts at the TCP; its joint torque is
``tau = J_lin(q)^T (F n)`` with ``J_lin`` the linear rows of the world-aligned TCP Jacobian
(:meth:`weldopt.Robot.geometric_jacobian`). The force is never negative: the laws only push.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from weldopt._io import report_dict
from weldopt.errors import InputError

if TYPE_CHECKING:
    from weldopt.core.workpiece import Workpiece

__all__ = [
    "CONTACT_LAWS",
    "ContactParams",
    "smoothstep",
    "linear_force",
    "nonlinear_force",
    "normal_force",
    "scalar_law",
    "tangent_stiffness",
    "penetration",
]

CONTACT_LAWS = ("linear", "nonlinear")
"""The contact laws, as named in the task file's ``[contact] law``."""


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(f"contact {name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"contact {name} must be finite, got {value!r}")
    return x


@dataclass(frozen=True)
class ContactParams:
    """The ``[contact]`` table: a contact law and its parameters, checked at construction.

    The task reader (:mod:`weldopt.taskfile`) builds it from the table; a task without one has no
    contact (``None``).

    Attributes:
        law: ``"linear"`` or ``"nonlinear"`` (:data:`CONTACT_LAWS`).
        k: Contact stiffness, > 0: [N/m] for the linear law, [N/m^e] for the nonlinear law.
        b: Contact damping, >= 0 [N s/m].
        exponent: Penetration exponent ``e`` > 0 (nonlinear law; 1 gives the linear stiffness).
        x_full: Penetration for full damping ``x_full`` > 0 [m] (nonlinear law).

    Raises:
        InputError: Unknown law, or a parameter out of range (negative stiffness or damping,
            non-positive exponent or ``x_full``, non-finite values); the message names it.
    """

    law: str = "linear"
    k: float = 1e5
    b: float = 500.0
    exponent: float = 1.5
    x_full: float = 1e-4

    def __post_init__(self) -> None:
        if self.law not in CONTACT_LAWS:
            raise InputError(
                f"unknown contact law {self.law!r}; "
                f"choose one of {', '.join(map(repr, CONTACT_LAWS))}"
            )
        k = _finite("k", self.k)
        b = _finite("b", self.b)
        e = _finite("exponent", self.exponent)
        x_full = _finite("x_full", self.x_full)
        if k <= 0.0:
            raise InputError(f"contact stiffness k must be > 0 [N/m], got {k:g}")
        if b < 0.0:
            raise InputError(f"contact damping b must be >= 0 [N s/m], got {b:g}")
        if e <= 0.0:
            raise InputError(f"contact penetration exponent must be > 0, got {e:g}")
        if x_full <= 0.0:
            raise InputError(
                f"contact x_full (penetration for full damping) must be > 0 [m], got {x_full:g}"
            )
        for name, x in (("k", k), ("b", b), ("exponent", e), ("x_full", x_full)):
            object.__setattr__(self, name, x)

    def as_dict(self) -> dict[str, Any]:
        """``{"law", "k", "b", "exponent", "x_full"}``, as in the report's ``contact`` section."""
        return report_dict(self)


def smoothstep(u: np.ndarray | float) -> np.ndarray:
    """``3u^2 - 2u^3`` with ``u`` clipped to ``[0, 1]``: 0 at 0, 1 at 1, zero slope at both ends.

    Args:
        u: Any shape.

    Returns:
        Same shape as ``u``, in ``[0, 1]``.
    """
    x = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def linear_force(
    x_pen: np.ndarray | float, v_pen: np.ndarray | float, k: float, b: float
) -> np.ndarray:
    """The linear law: ``k x + b v``, ``k x`` or 0.

    ``k x + b v`` when ``x > 0`` and ``v > 0``; ``k x`` when ``x > 0`` and ``v <= 0`` (no
    damping while the penetration decreases); 0 when ``x <= 0``.

    Args:
        x_pen: Penetration [m], any shape.
        v_pen: Penetration rate [m/s], broadcastable with ``x_pen``.
        k: Stiffness [N/m].
        b: Damping [N s/m].

    Returns:
        Normal force [N], the broadcast shape, >= 0 for ``k, b >= 0``.
    """
    x = np.asarray(x_pen, dtype=float)
    v = np.asarray(v_pen, dtype=float)
    inside = x > 0.0
    damping = np.where(inside & (v > 0.0), b * v, 0.0)
    return np.where(inside, k * x, 0.0) + damping


def nonlinear_force(
    x_pen: np.ndarray | float,
    v_pen: np.ndarray | float,
    k: float,
    b: float,
    exponent: float,
    x_full: float,
) -> np.ndarray:
    """The nonlinear law: ``k x^e + b v smoothstep(x / x_full)``, ``k x^e`` or 0.

    ``k x^e + b v smoothstep(x / x_full)`` when ``x > 0`` and ``v > 0``; ``k x^e`` when
    ``x > 0`` and ``v <= 0``; 0 when ``x <= 0``.

    Args:
        x_pen: Penetration [m], any shape.
        v_pen: Penetration rate [m/s], broadcastable with ``x_pen``.
        k: Stiffness [N/m^e].
        b: Damping at full damping [N s/m].
        exponent: Penetration exponent ``e`` > 0.
        x_full: Penetration for full damping [m] > 0.

    Returns:
        Normal force [N], the broadcast shape.
    """
    x = np.asarray(x_pen, dtype=float)
    v = np.asarray(v_pen, dtype=float)
    inside = x > 0.0
    xp = np.where(inside, x, 0.0)  # no fractional power of a negative number
    stiffness = np.where(inside, k * xp**exponent, 0.0)
    damping = np.where(inside & (v > 0.0), b * v * smoothstep(xp / x_full), 0.0)
    return stiffness + damping


def normal_force(
    x_pen: np.ndarray | float, v_pen: np.ndarray | float, params: ContactParams
) -> np.ndarray:
    """The normal force [N] of ``params``' law at penetration ``x_pen`` and rate ``v_pen``.

    Args:
        x_pen: Penetration [m], any shape.
        v_pen: Penetration rate [m/s], broadcastable with ``x_pen``.
        params: The law and its parameters.

    Returns:
        Normal force [N] along the plane normal, the broadcast shape.
    """
    if params.law == "linear":
        return linear_force(x_pen, v_pen, params.k, params.b)
    return nonlinear_force(x_pen, v_pen, params.k, params.b, params.exponent, params.x_full)


def scalar_law(params: ContactParams) -> Callable[[float, float], float]:
    """The law as a plain-Python function of two floats, for the simulation's inner loop.

    Identical to :func:`normal_force` on scalars (checked by the tests) but without numpy's
    per-call overhead.

    Args:
        params: The law and its parameters.

    Returns:
        ``force(x_pen [m], v_pen [m/s]) -> F [N]``.
    """
    k, b = params.k, params.b
    if params.law == "linear":

        def linear(x: float, v: float) -> float:
            if x <= 0.0:
                return 0.0
            return k * x + b * v if v > 0.0 else k * x

        return linear
    e, x_full = params.exponent, params.x_full

    def nonlinear(x: float, v: float) -> float:
        if x <= 0.0:
            return 0.0
        f = k * x**e
        if v > 0.0:
            u = x / x_full
            f += b * v * (1.0 if u >= 1.0 else u * u * (3.0 - 2.0 * u))
        return f

    return nonlinear


def tangent_stiffness(x_pen: np.ndarray | float, params: ContactParams) -> np.ndarray:
    """``dF/dx`` of the stiffness force [N/m] at penetration ``x_pen`` [m] (0 out of contact).

    ``k`` for the linear law, ``k e x^(e-1)`` for the nonlinear law.
    """
    x = np.asarray(x_pen, dtype=float)
    inside = x > 0.0
    if params.law == "linear":
        return np.where(inside, params.k, 0.0)
    xp = np.where(inside, x, 1.0)
    return np.where(inside, params.k * params.exponent * xp ** (params.exponent - 1.0), 0.0)


def penetration(workpiece: Workpiece, p_tcp: np.ndarray, t: np.ndarray | float = 0.0) -> np.ndarray:
    """Penetration of TCP positions into the (moving) workpiece plane.

    Args:
        workpiece: The plate (``point``, unit ``normal``, ``motion``).
        p_tcp: ``(..., 3)`` TCP positions in frame 0 [m].
        t: Times [s], broadcastable with ``p_tcp[..., 0]``.

    Returns:
        ``(...)`` penetration ``x_pen = -signed_distance`` [m], > 0 behind the plate surface.
    """
    return -np.asarray(workpiece.signed_distance(np.asarray(p_tcp, dtype=float), t), dtype=float)
