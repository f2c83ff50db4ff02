"""Modified Denavit-Hartenberg (Khalil-Kleinfinger) rows and their transforms.

One row ``(alpha, d, theta_offset, r)`` describes the pose of frame ``i`` in frame ``i-1``:

    T_{i-1,i} = rotX(alpha_i) . transX(d_i) . rotZ(theta_i) . transZ(r_i),
    theta_i = direction_i q_i + theta_offset_i,

where ``q_i`` is the joint value in the controller's coordinates (what the pendant shows) and
``direction_i`` is ``+1`` or ``-1`` (``-1`` for a joint whose controller sign is opposite to the
model's, e.g. KUKA's A1, A4 and A6),

which, written out, is (c = cos, s = sin)::

    [[ c(th),        -s(th),         0,        d        ],
     [ c(al) s(th),   c(al) c(th),  -s(al),   -r s(al)  ],
     [ s(al) s(th),   s(al) c(th),   c(al),    r c(al)  ],
     [ 0,             0,             0,        1        ]]

This module is the one place where that product is written. :func:`mdh_transform` builds the
matrix for a float, for a numpy array of joint values (batched, shape ``(N,)`` giving
``(N, 4, 4)``) and for a CasADi ``SX``/``MX`` symbol; everything else calls it: the Pinocchio
joint placements of :mod:`weldopt.kinematics.robot` (the row at ``q = 0``, then a revolute-Z
joint, since ``T_{i-1,i}(q) = mdh_transform(row, 0) rotZ(direction q)``: a revolute joint about
``+z`` or, for ``direction = -1``, about ``-z``), the symbolic forward kinematics of
the NLP (:mod:`weldopt.planning.seam.nlp`, through :func:`fk_mdh`) and the viewer's link frames.
:func:`fk_mdh_columns` is the same product applied factor by factor to the columns of ``R`` for
large batches in a joint-first layout (the FK residuals of the batched closed-form IK, where it
is cheaper than multiplying ``(8, N, 4, 4)`` matrices; :func:`fk_mdh_batch` gives its result as
``(N, 4, 4)`` poses, for a trajectory's); ``tests/test_mdh.py`` holds them equal to round-off.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MDHRow",
    "as_rows",
    "mdh_transform",
    "fk_mdh",
    "fk_mdh_frames",
    "fk_mdh_columns",
    "fk_mdh_batch",
    "is_casadi",
]


@dataclass(frozen=True)
class MDHRow:
    """One modified-DH row, in the order in which the transform applies its parameters.

    Attributes:
        alpha: Rotation about ``x_{i-1}`` [rad].
        d: Translation along ``x_{i-1}`` [m].
        theta_offset: Constant added to the joint angle,
            ``theta_i = direction q_i + theta_offset`` [rad].
        r: Translation along ``z_i`` [m].
        direction: ``+1`` (default) or ``-1``: the sign of the controller's joint value relative
            to the model's rotation about ``z_i``.
    """

    alpha: float
    d: float
    theta_offset: float
    r: float
    direction: float = 1.0

    def __post_init__(self) -> None:
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise ValueError(f"MDHRow.direction must be +1 or -1, got {self.direction!r}")
        object.__setattr__(self, "direction", float(self.direction))
        for name in ("alpha", "d", "theta_offset", "r"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise TypeError(f"MDHRow.{name} must be a real number, got {value!r}")
            if not math.isfinite(float(value)):
                raise ValueError(f"MDHRow.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))


def as_rows(rows: Iterable[MDHRow | Sequence[float]]) -> tuple[MDHRow, ...]:
    """Normalise rows given as :class:`MDHRow` or ``(alpha, d, theta_offset, r)`` tuples.

    A tuple may have a fifth entry, the ``direction`` (``+1`` or ``-1``).

    Raises:
        TypeError: A row is neither an :class:`MDHRow` nor a sequence of four numbers.
        ValueError: A value is not finite.
    """
    out = []
    for i, row in enumerate(rows):
        if isinstance(row, MDHRow):
            out.append(row)
            continue
        values = tuple(row)
        if len(values) not in (4, 5):
            raise TypeError(
                f"row {i}: expected (alpha, d, theta_offset, r[, direction]), "
                f"got {len(values)} values"
            )
        out.append(MDHRow(*values))
    return tuple(out)


def is_casadi(x: Any) -> bool:
    """True for CasADi ``SX``, ``MX`` and ``DM`` objects (without importing CasADi)."""
    return type(x).__module__.split(".")[0] == "casadi"


def mdh_transform(row: MDHRow, q: Any) -> Any:
    """Homogeneous transform ``T_{i-1,i}`` of one row for the joint value ``q``.

    Args:
        row: The MDH row.
        q: Joint value [rad]: a float, a numpy array of shape ``(N,)``, or a scalar CasADi
            ``SX``/``MX``.

    Returns:
        ``(4, 4)`` array for a float, ``(N, 4, 4)`` array for shape ``(N,)``, or a 4x4 CasADi
        expression of the same type as ``q``.
    """
    ca_, sa_ = math.cos(row.alpha), math.sin(row.alpha)
    if is_casadi(q):
        import casadi

        th = (q if row.direction > 0 else -q) + row.theta_offset
        ct, st = casadi.cos(th), casadi.sin(th)
        return casadi.vertcat(
            casadi.horzcat(ct, -st, 0, row.d),
            casadi.horzcat(ca_ * st, ca_ * ct, -sa_, -row.r * sa_),
            casadi.horzcat(sa_ * st, sa_ * ct, ca_, row.r * ca_),
            casadi.horzcat(0, 0, 0, 1),
        )
    qa = np.asarray(q, dtype=float)
    th = (qa if row.direction > 0 else -qa) + row.theta_offset
    ct, st = np.cos(th), np.sin(th)
    out = np.zeros(th.shape + (4, 4))
    out[..., 0, 0] = ct
    out[..., 0, 1] = -st
    out[..., 0, 3] = row.d
    out[..., 1, 0] = ca_ * st
    out[..., 1, 1] = ca_ * ct
    out[..., 1, 2] = -sa_
    out[..., 1, 3] = -row.r * sa_
    out[..., 2, 0] = sa_ * st
    out[..., 2, 1] = sa_ * ct
    out[..., 2, 2] = ca_
    out[..., 2, 3] = row.r * ca_
    out[..., 3, 3] = 1.0
    return out


def fk_mdh_frames(rows: Sequence[MDHRow], q: Any) -> list[Any]:
    """Poses ``T_0_1, T_0_2, ..., T_0_n`` of every joint frame, by the explicit product.

    Args:
        rows: The ``n`` MDH rows.
        q: Joint values [rad]: numpy ``(n,)`` or ``(N, n)``, or a CasADi column of length ``n``.

    Returns:
        A list of ``n`` transforms, each ``(4, 4)`` / ``(N, 4, 4)`` or CasADi 4x4.
    """
    if is_casadi(q):
        import casadi

        if q.numel() != len(rows):
            raise ValueError(f"q has {q.numel()} entries, the robot has {len(rows)} joints")
        T: Any = casadi.SX.eye(4) if isinstance(q, casadi.SX) else casadi.MX.eye(4)
        frames = []
        for i, row in enumerate(rows):
            T = casadi.mtimes(T, mdh_transform(row, q[i]))
            frames.append(T)
        return frames
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (len(rows),):
        raise ValueError(f"q must have shape (..., {len(rows)}), got {q.shape}")
    frames = []
    T = None
    for i, row in enumerate(rows):
        Ti = mdh_transform(row, q[..., i])
        T = Ti if T is None else T @ Ti
        frames.append(T)
    return frames


def fk_mdh(rows: Sequence[MDHRow], q: Any) -> Any:
    """Pose ``T_0_n`` of the last frame, ``T_0_1 T_1_2 ... T_{n-1}_n``.

    Args:
        rows: The ``n`` MDH rows.
        q: Joint values [rad]: numpy ``(n,)`` or ``(N, n)``, or a CasADi column of length ``n``.

    Returns:
        ``(4, 4)`` or ``(N, 4, 4)`` numpy array, or a CasADi 4x4 expression.
    """
    return fk_mdh_frames(rows, q)[-1]


def fk_mdh_columns(
    rows: Sequence[MDHRow], q: np.ndarray, T_6_tcp: np.ndarray | None = None
) -> tuple[list[list[Any]], list[Any]]:
    """Pose of the last frame by the MDH product, factor by factor, in a joint-first layout.

    Each row applies ``rotX(alpha) transX(d) rotZ(direction q + offset) transZ(r)`` to the columns of
    ``R`` and to ``p`` (zero parameters are skipped), with the joint values as separate arrays so
    that every operation is elementwise on contiguous memory. Equal to :func:`fk_mdh` to
    round-off; cheaper for large batches.

    Args:
        rows: The ``n`` MDH rows.
        q: ``(n, ...)`` joint values [rad], joint axis first.
        T_6_tcp: ``(4, 4)`` tool pose in the last frame, or None for the last frame itself.

    Returns:
        ``R`` as nested lists ``R[i][j]`` of arrays of shape ``q.shape[1:]`` and ``p`` as a list
        of 3 such arrays [m].
    """
    R: list[list[Any]] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    p: list[Any] = [0.0, 0.0, 0.0]
    for j, row in enumerate(rows):
        if row.d:
            p = [p[i] + row.d * R[i][0] for i in range(3)]
        if row.alpha:
            ca, sa = math.cos(row.alpha), math.sin(row.alpha)
            R = [[r[0], ca * r[1] + sa * r[2], ca * r[2] - sa * r[1]] for r in R]
        qj = q[j] if row.direction > 0 else -q[j]
        th = qj + row.theta_offset if row.theta_offset else qj
        ct, st = np.cos(th), np.sin(th)
        R = [[ct * r[0] + st * r[1], ct * r[1] - st * r[0], r[2]] for r in R]
        if row.r:
            p = [p[i] + row.r * R[i][2] for i in range(3)]
    if T_6_tcp is not None:
        Tt = T_6_tcp
        p = [p[i] + sum(R[i][k] * Tt[k, 3] for k in range(3)) for i in range(3)]
        R = [[sum(R[i][k] * Tt[k, j] for k in range(3)) for j in range(3)] for i in range(3)]
    return R, p


def fk_mdh_batch(
    rows: Sequence[MDHRow], q: np.ndarray, T_6_tcp: np.ndarray | None = None
) -> np.ndarray:
    """Poses of a batch by :func:`fk_mdh_columns`, as ``(N, 4, 4)`` transforms.

    Args:
        rows: The ``n`` MDH rows.
        q: ``(N, n)`` joint values [rad].
        T_6_tcp: ``(4, 4)`` tool pose in the last frame, or None for the last frame itself.

    Returns:
        ``(N, 4, 4)`` poses ``T_0_n`` (``T_0_n T_6_tcp`` with a tool).
    """
    q = np.asarray(q, dtype=float)
    R, p = fk_mdh_columns(rows, np.ascontiguousarray(q.T), T_6_tcp)
    out = np.empty((q.shape[0], 4, 4))  # every entry set below (no 1.4 MB of zeros first)
    for i in range(3):
        for j in range(3):
            out[:, i, j] = R[i][j]
        out[:, i, 3] = p[i]
    out[:, 3, :3] = 0.0
    out[:, 3, 3] = 1.0
    return out
