"""One iteration of the iterative IK as a CasADi SX function, evaluated without compiling.

:func:`weldopt.kinematics.ik_iterative.solve_ik_iterative` with the analytic Jacobian spent most
of an iteration in the per-call overhead of numpy, SciPy and Pinocchio from Python (0.5-1.5 us a
call, a dozen calls an iteration). Here the whole iteration -- the pose and the world-aligned
Jacobian by the explicit MDH product (the rows the robot's Pinocchio model is built from, and
``T_6_tcp`` for the TCP), the FK errors, the operational error, the rule's step and what proves
it, the ``max_step`` scaling -- is one CasADi ``Function`` of a vector of floats, evaluated by
CasADi's SX virtual machine through its buffer interface (no compiler, no ``DM`` conversion:
about 0.5 us of call overhead, then a few ns an instruction).

A kernel takes an iteration only where it can show that the iteration is the one the solver's
rule defines; everywhere else it hands the iterate back unchanged and the solver's own path
(Pinocchio, LAPACK, the SVD) takes it, so that every stop other than a clear convergence --
``"singular"``, ``"stalled"``, ``"euler_singularity"``, ``"max_iterations"``, a residual near
``tol`` -- is decided by that path. The codes (:data:`CODE`):

* 0: a step was taken, the output's ``q`` is the next iterate;
* 3: converged: both FK errors below ``tol - band`` (``band = 1e-6 tol + 1e-13``: the MDH
  product and Pinocchio's FK agree to about 1e-15, see ``tests/test_ik_kernel.py``, so
  Pinocchio's errors are below ``tol`` too);
* 1 (fast kernel): the undamped step is not proven to be the rule's;
* 2: hand back: the errors within ``band`` of ``tol``, ``cos(beta)`` within 0.1 % of
  :data:`~weldopt.core.rotations.EULER_COS_BETA_TOL`, an angle error within 1e-9 rad of the wrap
  at ``+-pi``, a step that is not finite or not longer than ``step_tol (1 + 1e-6)``, or (damped
  kernel) ``sigma_min`` not found or the damped system too ill-conditioned.

The fast kernel proves ``sigma_min(J_g) > c`` by a Cholesky factorisation of ``J_g^T J_g - c^2 I``
with positive pivots (DLS: the solver's bound ``c``; Newton: ``c^2 = 1e-4 |J_g|_F^2 spread``,
stricter than the solver's ``1e-12``, so that the normal equations stay well conditioned:
condition below 1e4) and solves ``J_g^T J_g dq = J_g^T rhs`` by Cholesky. The damped kernel (DLS)
reduces ``G = J_a^T J_a`` to a tridiagonal ``T = Q^T G Q`` (Householder), finds its smallest
eigenvalue ``sigma_min(J_a)^2`` by Laguerre's method on ``det(T - mu I)`` from ``mu = 0`` (which
increases monotonically and cubically to it; accepted when the last step is below 1e-12 of it),
then the rule's damping and ``dq = Q (T + lambda^2 I)^-1 Q^T J_a^T e`` (the SVD form's
``V diag(s / (s^2 + lambda^2)) U^T e``); it hands back when the smallest eigenvalue of
``G + lambda^2 I`` is below 1e-6 of its trace.

The state vector (:data:`SIZE` floats) is the input and the output of both kernels: ``q``, the
target and the solve's parameters, then the outputs at the input ``q``. The parameters pass
through unchanged, so that two buffers can alternate as input and output without a copy.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from weldopt.core.rotations import EULER_COS_BETA_TOL
from weldopt.kinematics.mdh import MDHRow, fk_mdh_frames

__all__ = ["IterationKernels", "SIZE", "iteration_kernels", "kernel_functions"]

# layout of the state vector
Q = 0
"""``q`` (6 entries)."""
TARGET = 6
"""The target pose's 16 entries, row-major."""
X_ANG = 22
"""The target's Euler ZYX angles (3)."""
TOL, C_DLS2, NEWTON, MAX_STEP, STEP_TOL, DAMPING, THRESHOLD = range(25, 32)
"""``tol``; DLS's squared fast-step bound; 1 for Newton; ``max_step`` (inf for None);
``step_tol``; ``damping``; ``singular_threshold``."""
PARAMS_END = 32
RES, DP, ANG, CODE, DAMPED, WITHIN = range(32, 38)
"""Outputs at the input ``q``: ``max(dp, ang)``, the position and the rotation error, the code,
whether the step was damped, whether ``q`` is within the position limits."""
SIZE = 38

_NEWTON_BOUND = 1e-8
"""The Newton fast kernel's test: ``sigma_min(J_g)^2 > 1e-8 |J_g|_F^2 spread``."""

_LAGUERRE_STEPS = 4
"""Laguerre steps for ``sigma_min(J_a)^2``."""


def _chol_pivots(A: list[list[Any]]) -> tuple[list[list[Any]], list[Any], list[Any]]:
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


def _chol_solve(L: list[list[Any]], diag: list[Any], b: list[Any]) -> list[Any]:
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


def _gram(J: list[list[Any]]) -> list[list[Any]]:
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


def _matvec_t(J: list[list[Any]], x: list[Any]) -> list[Any]:
    """``J^T x``."""
    return [
        sum((J[k][i] * x[k] for k in range(1, len(J))), J[0][i] * x[0]) for i in range(len(J[0]))
    ]


def _matvec(J: list[list[Any]], x: list[Any]) -> list[Any]:
    """``J x``."""
    return [_dot(row, x) for row in J]


def _refine(
    J: list[list[Any]],
    e: list[Any],
    x: list[Any],
    lam2: Any,
    solve: Callable[[list[Any]], list[Any]],
) -> list[Any]:
    """One step of iterative refinement of ``(J^T J + lam2 I) x = J^T e`` on ``J`` itself."""
    r = [a - b for a, b in zip(e, _matvec(J, x), strict=True)]
    g = _matvec_t(J, r)
    if lam2 is not None:
        g = [a - lam2 * b for a, b in zip(g, x, strict=True)]
    dx = solve(g)
    return [a + b for a, b in zip(x, dx, strict=True)]


def _dot(a: list[Any], b: list[Any]) -> Any:
    return sum((x * y for x, y in zip(a[1:], b[1:], strict=True)), a[0] * b[0])


def _tridiagonal(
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
        norm = casadi.sqrt(_dot(x, x))
        alpha = casadi.if_else(x[0] >= 0.0, -norm, norm)
        v = [x[0] - alpha, *x[1:]]
        vv = _dot(v, v)
        beta = casadi.if_else(vv > 0.0, 2.0 / vv, 0.0)
        sub = [[A[i][j] for j in range(k + 1, n)] for i in range(k + 1, n)]
        p = [beta * _dot(row, v) for row in sub]
        K = 0.5 * beta * _dot(v, p)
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


def _reflect(reflectors: list[tuple[int, list[Any], Any]], x: list[Any]) -> list[Any]:
    """The reflectors applied to ``x`` in the given order."""
    x = list(x)
    for k, v, beta in reflectors:
        tail = x[k + 1 :]
        s = beta * _dot(v, tail)
        x[k + 1 :] = [t - s * vi for t, vi in zip(tail, v, strict=True)]
    return x


def _smallest_eigenvalue(a: list[Any], b: list[Any]) -> tuple[Any, Any]:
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
    for _ in range(_LAGUERRE_STEPS):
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


def _tridiagonal_solve(a: list[Any], b: list[Any], shift: Any, c: list[Any]) -> list[Any]:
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


def _wrap(a: Any) -> Any:
    """``(a + pi) % (2 pi) - pi`` with Python's floor modulo (the solver's wrap)."""
    import casadi

    two_pi = 2.0 * math.pi
    m = casadi.fmod(a + math.pi, two_pi)
    return casadi.if_else(m < 0.0, m + two_pi, m) - math.pi


def kernel_functions(
    rows: Sequence[MDHRow],
    T_tool: np.ndarray | None,
    lower: Sequence[float],
    upper: Sequence[float],
    limit_tol: float,
) -> tuple[Any, Any, Any]:
    """The DLS fast, the Newton fast and the damped kernel, Functions ``state -> state``.

    Args:
        rows: The six MDH rows.
        T_tool: ``T_6_tcp`` for the TCP frame, None for frame 6.
        lower: Joint position lower limits [rad].
        upper: Upper limits [rad].
        limit_tol: Slack on the limits for :data:`WITHIN`.
    """
    import casadi

    s = casadi.SX.sym("state", SIZE)
    x = [s[i] for i in range(SIZE)]
    q = x[Q : Q + 6]
    poses = fk_mdh_frames(rows, casadi.vertcat(*q))  # the MDH product, SX 4 x 4
    frames = [
        ([[T[i, j] for j in range(3)] for i in range(3)], [T[i, 3] for i in range(3)])
        for T in poses
    ]
    R, p = frames[-1]
    if T_tool is not None:
        Tt = np.asarray(T_tool, dtype=float)
        p = [p[i] + sum(R[i][k] * float(Tt[k, 3]) for k in range(3)) for i in range(3)]
        R = [[sum(R[i][k] * float(Tt[k, j]) for k in range(3)) for j in range(3)] for i in range(3)]
    # world-aligned Jacobian at the frame's origin: column j = dir_j [z_j x (p - p_j); z_j]
    cols = []
    for (Rj, pj), row in zip(frames, rows, strict=True):
        z = [Rj[i][2] * row.direction for i in range(3)]
        r = [p[i] - pj[i] for i in range(3)]
        cols.append(
            [z[1] * r[2] - z[2] * r[1], z[2] * r[0] - z[0] * r[2], z[0] * r[1] - z[1] * r[0], *z]
        )
    Jg = [[cols[j][i] for j in range(6)] for i in range(6)]

    # FK errors against the target (ik_iterative._errors)
    tgt = x[TARGET : TARGET + 16]
    pt = [tgt[3], tgt[7], tgt[11]]
    Rt = [tgt[0:3], tgt[4:7], tgt[8:11]]
    d = [p[i] - pt[i] for i in range(3)]
    dp = casadi.sqrt(_dot(d, d))

    def m(i: int, j: int) -> Any:  # (R^T R_t)_ij
        return R[0][i] * Rt[0][j] + R[1][i] * Rt[1][j] + R[2][i] * Rt[2][j]

    w = [m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)]
    ang = casadi.atan2(casadi.sqrt(_dot(w, w)) / 2.0, (m(0, 0) + m(1, 1) + m(2, 2) - 1.0) / 2.0)
    tol = x[TOL]
    band = 1e-6 * tol + 1e-13
    converged = casadi.logic_and(dp < tol - band, ang < tol - band)
    open_ = casadi.logic_or(dp > tol + band, ang > tol + band)

    # operational error (ik_iterative._operational_error)
    r00, r10, r20, r21, r22 = R[0][0], R[1][0], R[2][0], R[2][1], R[2][2]
    cb = casadi.hypot(r00, r10)
    alpha = casadi.atan2(r10 / cb, r00 / cb)
    beta = casadi.atan2(-r20, cb)
    gamma = casadi.atan2(r21 / cb, r22 / cb)
    e_ang = [_wrap(x[X_ANG] - alpha), _wrap(x[X_ANG + 1] - beta), _wrap(x[X_ANG + 2] - gamma)]
    e = [pt[0] - p[0], pt[1] - p[1], pt[2] - p[2], *e_ang]
    largest = casadi.fmax(casadi.fmax(casadi.fabs(e[3]), casadi.fabs(e[4])), casadi.fabs(e[5]))
    regular = casadi.logic_and(cb > EULER_COS_BETA_TOL * 1.001, largest < math.pi - 1e-9)
    base_ok = casadi.logic_and(open_, regular)
    ca_, sa_, sb = r00 / cb, r10 / cb, -r20
    within: Any = 1.0
    for i in range(6):
        inside = casadi.logic_and(q[i] >= lower[i] - limit_tol, q[i] <= upper[i] + limit_tol)
        within = casadi.logic_and(within, inside)
    outputs = [casadi.fmax(dp, ang), dp, ang]

    def finish(dq: list[Any], ok: Any, damped: Any, not_proven: Any) -> Any:
        """The state after the step ``dq`` when ``ok`` and it is a step, else unchanged."""
        norm = casadi.sqrt(_dot(dq, dq))
        max_step = x[MAX_STEP]
        scale = casadi.if_else(norm > max_step, max_step / norm, 1.0)
        length = casadi.fmin(norm, max_step)
        step = casadi.logic_and(ok, length < math.inf)
        step = casadi.logic_and(step, length >= x[STEP_TOL] * (1.0 + 1e-6))
        out = [casadi.if_else(step, x[Q + i] + dq[i] * scale, x[Q + i]) for i in range(6)]
        out += x[6:PARAMS_END]
        code = casadi.if_else(
            step,
            0.0,
            casadi.if_else(converged, 3.0, casadi.if_else(not_proven, 1.0, 2.0)),
        )
        return casadi.vertcat(*out, *outputs, code, casadi.if_else(step, damped, 0.0), within)

    # ---- fast kernels: the undamped step, proven (DLS; Newton, its solve refined once)
    G = _gram(Jg)
    up, down = 1.0 + casadi.fabs(sb), 1.0 - casadi.fabs(sb)
    trace = sum((G[i][i] for i in range(1, 6)), G[0][0])
    rhs = [
        e[0],
        e[1],
        e[2],
        -sa_ * e[4] + ca_ * cb * e[5],
        ca_ * e[4] + sa_ * cb * e[5],
        e[3] - sb * e[5],
    ]
    L, diag, _ = _chol_pivots(G)

    def solve_g(b: list[Any]) -> list[Any]:
        return _chol_solve(L, diag, b)

    dq = solve_g(_matvec_t(Jg, rhs))
    fast_fns = []
    for newton in (False, True):
        c2 = _NEWTON_BOUND * trace * up / down if newton else x[C_DLS2] * up
        shifted = [[G[i][j] - (c2 if i == j else 0.0) for j in range(6)] for i in range(6)]
        _, _, pivots = _chol_pivots(shifted)
        proven = c2 > 0.0
        for pv in pivots:
            proven = casadi.logic_and(proven, pv > 0.0)
        step = _refine(Jg, rhs, dq, None, solve_g) if newton else dq
        out = finish(
            step,
            casadi.logic_and(base_ok, proven),
            0.0,
            casadi.logic_and(base_ok, casadi.logic_not(proven)),
        )
        name = "ik_newton_iteration" if newton else "ik_fast_iteration"
        fast_fns.append(casadi.Function(name, [s], [out]))

    # ---- damped kernel (DLS): the rule's step from sigma_min(J_a)^2
    E_inv = [[ca_ * sb / cb, sa_ * sb / cb, 1.0], [-sa_, ca_, 0.0], [ca_ / cb, sa_ / cb, 0.0]]
    Ja = Jg[:3] + [
        [E_inv[i][0] * Jg[3][j] + E_inv[i][1] * Jg[4][j] + E_inv[i][2] * Jg[5][j] for j in range(6)]
        for i in range(3)
    ]
    Ga = _gram(Ja)
    trace_a = sum((Ga[i][i] for i in range(1, 6)), Ga[0][0])
    a_, b_, reflectors = _tridiagonal(Ga)
    mu, last = _smallest_eigenvalue(a_, b_)
    thr = x[THRESHOLD]
    damped = mu < thr * thr
    norm_e = casadi.sqrt(_dot(e, e))
    gain = x[DAMPING] ** 2 / (thr * thr) * casadi.fmin(1.0, norm_e)  # d lambda^2 / d mu
    lam2 = casadi.if_else(damped, gain * (thr * thr - mu), 0.0)
    # the step's relative error from the error of mu (at most the last step) below 1e-11
    found = casadi.logic_and(casadi.fabs(last) * gain <= 1e-11 * (mu + lam2), mu > 0.0)
    conditioned = mu + lam2 > 1e-10 * (trace_a + 6.0 * lam2)

    def solve_a(b: list[Any]) -> list[Any]:
        c = _reflect(reflectors, b)
        return _reflect(reflectors[::-1], _tridiagonal_solve(a_, b_, lam2, c))

    dq_d = _refine(Ja, e, solve_a(_matvec_t(Ja, e)), lam2, solve_a)
    ok_d = casadi.logic_and(casadi.logic_and(base_ok, found), conditioned)
    damped_out = finish(dq_d, ok_d, casadi.if_else(damped, 1.0, 0.0), 0.0)
    damped_fn = casadi.Function("ik_damped_iteration", [s], [damped_out])
    return fast_fns[0], fast_fns[1], damped_fn


class _Bound:
    """A kernel bound to two state vectors both ways: ``forward`` ``a -> b``, ``backward``."""

    def __init__(self, fn: Any, a: np.ndarray, b: np.ndarray) -> None:
        self._buffers: list[Any] = []
        self.forward = self._bind(fn, a, b)
        self.backward = self._bind(fn, b, a)

    def _bind(self, fn: Any, src: np.ndarray, dst: np.ndarray) -> Callable[[], None]:
        buf, trigger = fn.buffer()
        buf.set_arg(0, src.data)
        buf.set_res(0, dst.data)
        self._buffers.append(buf)  # the buffer must outlive its trigger
        return trigger  # type: ignore[no-any-return]


class IterationKernels:
    """The kernels of one robot and frame, bound to the two state vectors ``a`` and ``b``.

    Attributes:
        a: A state vector (:data:`SIZE` floats).
        b: The other.
        calls: ``calls[kind][side]()`` evaluates the DLS fast (``kind`` 0), the damped (1) or
            the Newton fast (2) kernel from ``a`` into ``b`` (``side`` 0) or from ``b`` into
            ``a`` (1).
    """

    def __init__(self, fast: Any, newton: Any, damped: Any) -> None:
        self.a = np.zeros(SIZE)
        self.b = np.zeros(SIZE)
        self.states = (self.a, self.b)
        bound = [_Bound(fn, self.a, self.b) for fn in (fast, damped, newton)]
        self._bound = bound
        self.calls = tuple((k.forward, k.backward) for k in bound)


_cache: weakref.WeakKeyDictionary[Any, dict[tuple[int, str], IterationKernels | None]] = (
    weakref.WeakKeyDictionary()
)


def _build(robot: Any, frame: str) -> IterationKernels | None:
    """The kernels, or None when the robot's FK is not the MDH product of its rows."""
    try:
        rows = tuple(robot.rows)
        lim = robot.limits
        lower, upper = lim.position_lower.tolist(), lim.position_upper.tolist()
        tool = np.asarray(robot.T_6_tcp, dtype=float) if frame == "tcp" else None
        if len(rows) != 6 or not all(isinstance(r, MDHRow) for r in rows):
            return None
    except (AttributeError, TypeError, ValueError):
        return None
    from weldopt.kinematics.ik_inputs import LIMIT_TOL

    kernels = IterationKernels(*kernel_functions(rows, tool, lower, upper, LIMIT_TOL))
    # the kernel's pose must be the robot's: checked at two configurations
    pose_jacobian = robot.pose_jacobian_function(frame)
    for qc in (np.zeros(6), np.array([0.3, -0.7, 0.5, -1.1, 0.9, 0.4])):
        F, _ = pose_jacobian(qc)
        st = kernels.a
        st[:] = 0.0
        st[Q : Q + 6] = qc
        st[TARGET : TARGET + 16] = F.ravel()
        st[TOL] = 1.0
        st[MAX_STEP] = math.inf
        kernels.calls[0][0]()
        out = kernels.b
        if not (out[DP] <= 1e-9 and out[ANG] <= 1e-9):
            return None
    return kernels


def iteration_kernels(robot: Any, frame: str) -> IterationKernels | None:
    """The kernels of ``robot`` and ``frame`` (``"flange"`` or ``"tcp"``), cached per robot.

    None when the robot does not give six MDH rows whose product is its FK. Each thread gets
    its own (a pair of state vectors is written by every call), so that solves of one robot in
    two threads do not share them.
    """
    try:
        per = _cache.get(robot)
    except TypeError:  # not weakly referenceable
        return None
    if per is None:
        per = _cache[robot] = {}
    key = (threading.get_ident(), frame)
    if key not in per:
        per[key] = _build(robot, frame)
    return per[key]
