"""Reductions over the rows of tall arrays, with numpy's values, several times faster.

A trajectory's samples are tall ``(K, n)`` arrays (``K`` ~ 10,000, ``n`` = 3 or 6). NumPy
reduces such an array over ``axis=0`` in inner loops of ``n`` elements, and
``np.linalg.norm(v, axis=1)`` goes through a general reduction: for ``K`` = 10,884 samples of 6
joints, ``a.max(axis=0)`` takes ~370 us where the same maxima of the contiguous transpose take
~80 us, and the norms of ``(K, 3)`` points ~240 us against ~40 us by columns. The functions here
give the same values, bit for bit (``tests/test_reductions.py``): a maximum is exact in any
order, and the sum of three squares is added in numpy's order.
"""

from __future__ import annotations

import numpy as np

__all__ = ["column_max", "column_min", "row_norms", "cross_rows"]


def column_max(a: np.ndarray) -> np.ndarray:
    """The largest entry of each column: ``a.max(axis=0)``, by the rows of the transpose.

    The values are ``a.max(axis=0)``'s (NaN propagates). Only which zero is returned in a
    column holding both ``0.0`` and ``-0.0`` (and none larger) is left to numpy's order, as
    with ``max`` itself: use it on magnitudes and ratios of magnitudes.

    Args:
        a: ``(K, n)`` with ``K >= 1``.

    Returns:
        ``(n,)``.

    Raises:
        ValueError: ``a`` has no rows (as ``max``).
    """
    return np.ascontiguousarray(np.asarray(a).T).max(axis=1)


def column_min(a: np.ndarray) -> np.ndarray:
    """The smallest entry of each column: ``a.min(axis=0)``, by the rows of the transpose.

    As :func:`column_max` (the values are ``a.min(axis=0)``'s, NaN propagates; which zero a
    column holding both ``0.0`` and ``-0.0`` gives is numpy's order's).

    Args:
        a: ``(K, n)`` with ``K >= 1``.

    Returns:
        ``(n,)``.

    Raises:
        ValueError: ``a`` has no rows (as ``min``).
    """
    return np.ascontiguousarray(np.asarray(a).T).min(axis=1)


def row_norms(v: np.ndarray) -> np.ndarray:
    """The Euclidean norm of each row of ``v``: ``np.linalg.norm(v, axis=1)``, by columns.

    ``np.linalg.norm`` sums the squares of a row from the first to the last; so does this, one
    column at a time, so the values are the same to the last bit.

    Args:
        v: ``(K, 3)`` vectors.

    Returns:
        ``(K,)`` a new array.
    """
    v = np.asarray(v, dtype=float)
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    s = x * x
    s += y * y
    s += z * z
    return np.sqrt(s, out=s)


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The cross product of each pair of rows: ``np.cross(u, v)`` for ``(K, 3)`` arrays.

    ``np.cross`` copies both operands and writes each component through the rows' stride; here
    each component is computed from the columns as ``np.cross`` does (``u1 v2 - u2 v1``, ...:
    the same products and differences), so the values are the same to the last bit, ~4x faster
    on ~10,000 rows.

    Args:
        u: ``(K, 3)``.
        v: ``(K, 3)``.

    Returns:
        ``(K, 3)`` a new array.
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    c0 = u1 * v2
    c0 -= u2 * v1
    c1 = u2 * v0
    c1 -= u0 * v2
    c2 = u0 * v1
    c2 -= u1 * v0
    return np.column_stack([c0, c1, c2])
