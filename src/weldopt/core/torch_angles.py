"""The torch in a welder's terms: work, travel and roll angles in the seam frame.

Seam frame at a sample: ``t`` the seam tangent projected into the plate (direction of
travel), ``n`` the plate normal (towards the torch), ``b = n x t`` (to the left of the
travel direction, seen from the torch). The torch axis ``a`` (``z_tcp``, pointing at the
plate) has

- work angle ``atan2(a.b, -a.n)``: tilt across the seam (0: perpendicular to the plate);
- travel angle ``atan2(a.t, -a.n)``: tilt along the seam, **> 0 push** (the torch points ahead
  along the travel direction), < 0 drag.

:func:`torch_orientation` builds ``R_0_tcp = [x, y, a]`` from the angles: ``a`` is the
normalised ``tan(travel) t + tan(work) b - n`` (so both angles are exactly the requested
ones), and at ``roll = 0`` the ``x_tcp`` axis lies in the plane of ``a`` and ``t``, towards
``+t``; a roll turns it about ``a`` (right-handed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from weldopt.core.reductions import cross_rows, row_norms
from weldopt.errors import InputError

__all__ = [
    "TorchAngles",
    "seam_frame",
    "torch_orientation",
    "angles_of",
    "work_travel_of",
    "MAX_TORCH_ANGLE_DEG",
]

MAX_TORCH_ANGLE_DEG = 80.0
"""Largest work or travel angle [deg] accepted (at 90 deg the torch lies in the plate)."""


def seam_frame(
    tangent: np.ndarray, normal: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The seam frame ``(t, b, n)`` at each sample.

    Args:
        tangent: ``(N, 3)`` seam tangents (any length > 0).
        normal: ``(3,)`` plate normal (normalised here).

    Returns:
        ``t``, ``b``, ``n``, each ``(N, 3)`` unit vectors, right-handed ``b = n x t``.

    Raises:
        InputError: At a sample the seam runs along the normal (no tangent in the plate).
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    tg = np.atleast_2d(np.asarray(tangent, dtype=float))
    t = tg - np.outer(tg @ n, n)
    nt = row_norms(t)
    if np.any(nt < 1e-9):
        k = int(np.flatnonzero(nt < 1e-9)[0])
        raise InputError(f"sample {k}: the seam runs along the workpiece normal; no seam frame")
    t = t / nt[:, None]
    nn = np.broadcast_to(n, t.shape).copy()
    return t, cross_rows(nn, t), nn


def torch_orientation(
    tangent: np.ndarray,
    normal: np.ndarray,
    work: float,
    travel: float,
    roll: float = 0.0,
) -> np.ndarray:
    """``(N, 3, 3)`` torch orientations ``R_0_tcp`` from the angles [rad] in the seam frame.

    Args:
        tangent: ``(N, 3)`` seam tangents.
        normal: ``(3,)`` plate normal, towards the torch.
        work: Work angle [rad], ``|work| < 90 deg``.
        travel: Travel angle [rad] (> 0 push), ``|travel| < 90 deg``.
        roll: Turn of the torch about its own axis [rad] (0: ``x_tcp`` in the plane of the axis
            and ``t``, towards ``+t``).
    """
    for name, v in (("work", work), ("travel", travel)):
        if not (math.isfinite(v) and abs(v) < math.pi / 2):
            raise InputError(f"the {name} angle must be finite and below 90 deg, got {v!r} rad")
    t, b, n = seam_frame(tangent, normal)
    a = math.tan(travel) * t + math.tan(work) * b - n
    a /= np.linalg.norm(a, axis=1)[:, None]
    x0 = t - np.einsum("ij,ij->i", t, a)[:, None] * a
    x0 /= np.linalg.norm(x0, axis=1)[:, None]
    y0 = np.cross(a, x0)
    x = math.cos(roll) * x0 + math.sin(roll) * y0
    y = np.cross(a, x)
    return np.stack([x, y, a], axis=2)


def angles_of(R: np.ndarray, tangent: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``(N, 3)``: work, travel and roll angles [rad] of orientations ``R`` ``(N, 3, 3)``.

    The roll is measured as :func:`torch_orientation` defines it: the angle about the torch axis
    from the projection of ``t`` onto the plane normal to the axis to ``x_tcp``.
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    t, b, n = seam_frame(tangent, normal)
    a, x = R[:, :, 2], R[:, :, 0]
    work, travel = _work_travel(a, t, b, n)
    x0 = t - _dot(t, a)[:, None] * a
    x0 /= row_norms(x0)[:, None]
    roll = np.arctan2(_dot(np.cross(x0, x), a), _dot(x0, x))
    return np.stack([work, travel, roll], axis=1)


def work_travel_of(R: np.ndarray, tangent: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``(N, 2)``: the work and travel angles [rad] of :func:`angles_of`, without the roll.

    The same values as ``angles_of(R, tangent, normal)[:, :2]``, for a caller that checks
    only these two (:func:`weldopt.planning.checks.weld_checks.verify_weld`).
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    t, b, n = seam_frame(tangent, normal)
    return np.stack(_work_travel(R[:, :, 2], t, b, n), axis=1)


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products of ``(N, 3)`` arrays."""
    return np.einsum("ij,ij->i", u, v)


def _work_travel(
    a: np.ndarray, t: np.ndarray, b: np.ndarray, n: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Work and travel angles ``(N,)`` [rad] of torch axes ``a`` in the seam frames ``(t, b, n)``."""
    an = -_dot(a, n)
    return np.arctan2(_dot(a, b), an), np.arctan2(_dot(a, t), an)


@dataclass(frozen=True)
class TorchAngles:
    """The torch given in the seam frame (``[seam] work_angle_deg``, ``travel_angle_deg``, ``roll_deg``).

    Attributes:
        work: Work angle [rad].
        travel: Travel angle [rad], > 0 push, < 0 drag.
        roll: Turn about the torch axis [rad].
    """

    work: float
    travel: float
    roll: float = 0.0

    def orientations(self, tangent: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """``(N, 3, 3)`` ``R_0_tcp`` at seam tangents ``(N, 3)`` (:func:`torch_orientation`)."""
        return torch_orientation(tangent, normal, self.work, self.travel, self.roll)

    def as_dict(self) -> dict[str, float]:
        """The angles in degrees, as the task file writes them."""
        return {
            "work_angle_deg": math.degrees(self.work),
            "travel_angle_deg": math.degrees(self.travel),
            "roll_deg": math.degrees(self.roll),
        }
