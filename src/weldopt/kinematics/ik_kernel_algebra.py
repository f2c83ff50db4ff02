"""The symbolic linear algebra of the iterative IK's SX kernels (:mod:`weldopt.kinematics.ik_kernel`).

Functions of lists of CasADi ``SX`` scalars (or floats): Cholesky, Gram matrices, products,
one step of iterative refinement, the Householder tridiagonal form, Laguerre's method for the
smallest eigenvalue of a symmetric tridiagonal matrix, and the DLS rule's damped step built on
them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = [
    "LAGUERRE_STEPS",
    "chol_pivots",
    "chol_solve",
    "damped_step",
    "dot",
    "gram",
    "matvec",
    "matvec_t",
    "refine",
    "reflect",
    "smallest_eigenvalue",
    "tridiagonal",
    "tridiagonal_solve",
]

LAGUERRE_STEPS = 4
"""Laguerre steps for ``sigma_min(J_a)^2``."""


def chol_pivots(A: list[list[Any]]) -> tuple[list[list[Any]], list[Any], list[Any]]:
    """Cholesky factor of a symmetric ``A`` (lower triangle read): ``L``, ``diag(L)``, pivots."""
    import casadi

    n = len(A)
    L: list[list[Any]] = [[0.0] * n for _ in range(n)]
    pivots: list[Any] = []
    for j in range(n):
        s = A[j][j]
        for k in range(j):
            s = s - L[j][k] * L[j][k]
        pivots.append(s)
        L[j][j] = casadi.sqrt(s)
        for i in range(j + 1, n):
            t = A[i][j]
            for k in range(j):
                t = t - L[i][k] * L[j][k]
            L[i][j] = t / L[j][j]
    return L, [L[j][j] for j in range(n)], pivots


def chol_solve(L: list[list[Any]], diag: list[Any], b: list[Any]) -> list[Any]:
    """``x`` with ``L L^T x = b``."""
    n = len(b)
    y: list[Any] = []
    for i in range(n):
        t = b[i]
        for k in range(i):
            t = t - L[i][k] * y[k]
        y.append(t / diag[i])
    x: list[Any] = [0.0] * n
    for i in reversed(range(n)):
        t = y[i]
        for k in range(i + 1, n):
            t = t - L[k][i] * x[k]
        x[i] = t / diag[i]
    return x


def gram(J: list[list[Any]]) -> list[list[Any]]:
    """``J^T J`` of a list of rows (symmetric, both triangles the same expressions)."""
    n = len(J[0])
    G: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = J[0][i] * J[0][j]
            for k in range(1, len(J)):
                s = s + J[k][i] * J[k][j]
            G[i][j] = G[j][i] = s
    return G


def matvec_t(J: list[list[Any]], x: list[Any]) -> list[Any]:
    """``J^T x``."""
    return [
        sum((J[k][i] * x[k] for k in range(1, len(J))), J[0][i] * x[0]) for i in range(len(J[0]))
    ]


def matvec(J: list[list[Any]], x: list[Any]) -> list[Any]:
    """``J x``."""
    return [dot(row, x) for row in J]


def refine(
    J: list[list[Any]],
    e: list[Any],
    x: list[Any],
    lam2: Any,
    solve: Callable[[list[Any]], list[Any]],
) -> list[Any]:
    """One step of iterative refinement of ``(J^T J + lam2 I) x = J^T e`` on ``J`` itself."""
    r = [a - b for a, b in zip(e, matvec(J, x), strict=True)]
    g = matvec_t(J, r)
    if lam2 is not None:
        g = [a - lam2 * b for a, b in zip(g, x, strict=True)]
    dx = solve(g)
    return [a + b for a, b in zip(x, dx, strict=True)]


def dot(a: list[Any], b: list[Any]) -> Any:
    """``a . b``."""
    return sum((x * y for x, y in zip(a[1:], b[1:], strict=True)), a[0] * b[0])


def tridiagonal(
    G: list[list[Any]],
) -> tuple[list[Any], list[Any], list[tuple[int, list[Any], Any]]]:
    """Householder reduction ``T = Q^T G Q`` of a symmetric matrix.

    Returns:
        The diagonal of ``T``, its subdiagonal, and the reflectors ``(k, v, beta)``
        (``H = I - beta v v^T`` on the indices ``k + 1 ...``), ``Q = H_0 H_1 ...``.
    """
    import casadi

    n = len(G)
    A = [row[:] for row in G]
    diag: list[Any] = []
    off: list[Any] = []
    reflectors = []
    for k in range(n - 2):
        x = [A[i][k] for i in range(k + 1, n)]
        norm = casadi.sqrt(dot(x, x))
        alpha = casadi.if_else(x[0] >= 0.0, -norm, norm)
        v = [x[0] - alpha, *x[1:]]
        vv = dot(v, v)
        beta = casadi.if_else(vv > 0.0, 2.0 / vv, 0.0)
        sub = [[A[i][j] for j in range(k + 1, n)] for i in range(k + 1, n)]
        p = [beta * dot(row, v) for row in sub]
        K = 0.5 * beta * dot(v, p)
        w = [pi - K * vi for pi, vi in zip(p, v, strict=True)]
        m = len(v)
        for i in range(m):
            for j in range(i + 1):
                A[k + 1 + i][k + 1 + j] = A[k + 1 + j][k + 1 + i] = (
                    sub[i][j] - v[i] * w[j] - w[i] * v[j]
                )
        diag.append(A[k][k])
        off.append(casadi.if_else(vv > 0.0, alpha, x[0]))
        reflectors.append((k, v, beta))
    diag += [A[n - 2][n - 2], A[n - 1][n - 1]]
    off.append(A[n - 1][n - 2])
    return diag, off, reflectors


def reflect(reflectors: list[tuple[int, list[Any], Any]], x: list[Any]) -> list[Any]:
    """The reflectors applied to ``x`` in the given order."""
    x = list(x)
    for k, v, beta in reflectors:
        tail = x[k + 1 :]
        s = beta * dot(v, tail)
        x[k + 1 :] = [t - s * vi for t, vi in zip(tail, v, strict=True)]
    return x


def smallest_eigenvalue(a: list[Any], b: list[Any]) -> tuple[Any, Any]:
    """Smallest eigenvalue of the symmetric tridiagonal ``(a, b)`` by Laguerre's method.

    From ``mu = 0`` (below it when ``T`` is positive definite) on ``p(mu) = det(T - mu I)``,
    evaluated with its two derivatives by the three-term recurrence.

    Returns:
        The estimate and the last step.
    """
    import casadi

    n = len(a)
    mu: Any = 0.0
    step: Any = 0.0
    for _ in range(LAGUERRE_STEPS):
        p0, d0, s0 = 1.0, 0.0, 0.0  # P_{k-1}, P', P''
        p1, d1, s1 = a[0] - mu, -1.0, 0.0  # P_k
        for k in range(1, n):
            c = a[k] - mu
            b2 = b[k - 1] * b[k - 1]
            p2 = c * p1 - b2 * p0
            d2 = c * d1 - p1 - b2 * d0
            s2 = c * s1 - 2.0 * d1 - b2 * s0
            p0, d0, s0, p1, d1, s1 = p1, d1, s1, p2, d2, s2
        g = d1 / p1
        h = g * g - s1 / p1
        root = casadi.sqrt(casadi.fmax(0.0, (n - 1) * (n * h - g * g)))
        step = -n / (g - root)
        mu = mu + step
    return mu, step


def tridiagonal_solve(a: list[Any], b: list[Any], shift: Any, c: list[Any]) -> list[Any]:
    """``(T + shift I)^-1 c`` for a symmetric positive definite tridiagonal ``T`` (LDL^T)."""
    n = len(a)
    d = [a[0] + shift]
    lo: list[Any] = []
    z = [c[0]]
    for k in range(n - 1):
        lk = b[k] / d[k]
        lo.append(lk)
        d.append(a[k + 1] + shift - lk * b[k])
        z.append(c[k + 1] - lk * z[k])
    y: list[Any] = [0.0] * n
    y[n - 1] = z[n - 1] / d[n - 1]
    for k in reversed(range(n - 1)):
        y[k] = z[k] / d[k] - lo[k] * y[k + 1]
    return y


def damped_step(
    Jg: list[list[Any]], e: list[Any], euler: Sequence[Any], damping: Any, thr: Any
) -> tuple[list[Any], Any, Any]:
    """The rule's DLS step from ``sigma_min(J_a)^2``.

    Args:
        Jg: The world-aligned Jacobian's rows.
        e: The operational error.
        euler: ``cos(alpha)``, ``sin(alpha)``, ``sin(beta)``, ``cos(beta)`` of the pose.
        damping: The largest damping.
        thr: The singular threshold.

    Returns:
        The step, whether it is shown to be the rule's (``sigma_min`` found, the system well
        conditioned), and 1.0 when damped (0.0 if not).
    """
    import casadi

    ca_, sa_, sb, cb = euler
    E_inv = [[ca_ * sb / cb, sa_ * sb / cb, 1.0], [-sa_, ca_, 0.0], [ca_ / cb, sa_ / cb, 0.0]]
    Ja = Jg[:3] + [
        [E_inv[i][0] * Jg[3][j] + E_inv[i][1] * Jg[4][j] + E_inv[i][2] * Jg[5][j] for j in range(6)]
        for i in range(3)
    ]
    Ga = gram(Ja)
    trace_a = sum((Ga[i][i] for i in range(1, 6)), Ga[0][0])
    a_, b_, reflectors = tridiagonal(Ga)
    mu, last = smallest_eigenvalue(a_, b_)
    damped = mu < thr * thr
    norm_e = casadi.sqrt(dot(e, e))
    gain = damping**2 / (thr * thr) * casadi.fmin(1.0, norm_e)  # d lambda^2 / d mu
    lam2 = casadi.if_else(damped, gain * (thr * thr - mu), 0.0)
    # the step's relative error from the error of mu (at most the last step) below 1e-11
    found = casadi.logic_and(casadi.fabs(last) * gain <= 1e-11 * (mu + lam2), mu > 0.0)
    conditioned = mu + lam2 > 1e-10 * (trace_a + 6.0 * lam2)

    def solve_a(b: list[Any]) -> list[Any]:
        c = reflect(reflectors, b)
        return reflect(reflectors[::-1], tridiagonal_solve(a_, b_, lam2, c))

    dq = refine(Ja, e, solve_a(matvec_t(Ja, e)), lam2, solve_a)
    return dq, casadi.logic_and(found, conditioned), casadi.if_else(damped, 1.0, 0.0)
