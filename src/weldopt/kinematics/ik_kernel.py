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

* 0: a step was taken, the output's ``q`` is the next iterate; -1: the same, a damped step
  (DLS: the next iterate takes the damped kernel);
* 3: converged: both FK errors below ``tol - band`` (``band = 1e-6 tol + 1e-13``: the MDH
  product and Pinocchio's FK agree to about 1e-15, see ``tests/test_ik_kernel.py``, so
  Pinocchio's errors are below ``tol`` too);
* 1: (fast kernels) the undamped step is not proven to be the rule's; (convergence kernel) not
  shown converged;
* 2: hand back: the errors within ``band`` of ``tol``, ``cos(beta)`` within 0.1 % of
  :data:`~weldopt.core.rotations.EULER_COS_BETA_TOL`, an angle error within 1e-9 rad of the wrap
  at ``+-pi``, a step that is not finite or not longer than ``step_tol (1 + 1e-6)``, or (damped
  kernels) ``sigma_min`` not found or the damped system too ill-conditioned.

Without a step the output's ``q`` is not the iterate (the solver keeps the input's).

The fast kernel proves ``sigma_min(J_g) > c`` by a Cholesky factorisation of ``J_g^T J_g - c^2 I``
with positive pivots (DLS: the solver's bound ``c``; Newton: ``c^2 = 1e-8 |J_g|_F^2 spread``,
stricter than the solver's ``1e-12``, so that the normal equations stay well conditioned)
and solves ``J_g^T J_g dq = J_g^T rhs`` by Cholesky. The damped kernel (DLS)
reduces ``G = J_a^T J_a`` to a tridiagonal ``T = Q^T G Q`` (Householder), finds its smallest
eigenvalue ``sigma_min(J_a)^2`` by Laguerre's method on ``det(T - mu I)`` from ``mu = 0`` (which
increases monotonically and cubically to it; accepted when the last step is below 1e-12 of it),
then the rule's damping and ``dq = Q (T + lambda^2 I)^-1 Q^T J_a^T e`` (the SVD form's
``V diag(s / (s^2 + lambda^2)) U^T e``); it hands back when the smallest eigenvalue of
``G + lambda^2 I`` is below 1e-6 of its trace (:mod:`weldopt.kinematics.ik_kernel_algebra`).

Three more Functions serve the solver: the damped tail (the damped step from what the DLS fast
kernel wrote into the extras where it returned code 1, so that an iterate the fast kernel cannot
prove costs no second FK), the convergence kernel (the FK errors and code 3 alone, in the same
expressions, for an iterate the solver expects converged) and the prepare function (the
target's pose test and Euler angles, filling the parameter vector).

Two state vectors (:data:`SIZE` floats: ``q``, then the outputs at the input ``q``) alternate
as input and output; the parameter vector (:data:`PARAMS` floats: the target, its Euler angles,
the solve's parameters) is an input of every kernel, written once a solve.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from weldopt.core.rotations import EULER_COS_BETA_TOL, ROTATION_TOL
from weldopt.kinematics.ik_kernel_algebra import (
    chol_pivots,
    chol_solve,
    damped_step,
    dot,
    gram,
    matvec_t,
    refine,
)
from weldopt.kinematics.mdh import MDHRow, fk_mdh_frames

__all__ = ["IterationKernels", "PARAMS", "SIZE", "iteration_kernels", "kernel_functions"]

# layout of the state vector (two of them, alternating as a kernel's input and output)
Q = 0
"""``q`` (6 entries)."""
RES, DP, ANG, CODE, WITHIN = range(6, 11)
"""Outputs at the input ``q``: ``max(dp, ang)``, the position and the rotation error, the code
(:data:`CODES`), whether ``q`` is within the position limits (written by the convergence kernel
alone)."""
SIZE = 11

# layout of the parameter vector (one per solve, an input of every kernel)
TARGET = 0
"""The target pose's 16 entries, row-major."""
X_ANG = 16
"""The target's Euler ZYX angles (3)."""
TOL, C_DLS2, MAX_STEP, STEP_TOL, DAMPING, THRESHOLD = range(19, 25)
"""``tol``; DLS's squared fast-step bound; ``max_step`` (inf for None); ``step_tol``;
``damping``; ``singular_threshold``."""
POSE_OK = 25
"""1.0 when the target passes :func:`~weldopt.kinematics.ik_scalar.pose_ok`'s test."""
PARAMS = 26

# layout of the raw parameters, the input of the kernel that prepares the parameter vector:
# the target (16, row-major), its ``cos(beta) = math.hypot(T[0, 0], T[1, 0])`` (Python's, which
# can differ from C's in the last bit), then the six parameters from TOL on
RAW_CB = 16
RAW = 23

_NEWTON_BOUND = 1e-8
"""The Newton fast kernel's test: ``sigma_min(J_g)^2 > 1e-8 |J_g|_F^2 spread``."""

_OPTIONS = {"cse": True}
"""The kernels' Function options: common subexpressions computed once (the same operations on
the same operands, so the same floats; 4-6 % fewer instructions)."""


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
) -> tuple[Any, Any, Any, Any, Any]:
    """The DLS fast, the Newton fast, the damped, the convergence kernel and the damped tail.

    Each is a Function of the state and the parameter vector (the damped tail: and the
    extras) to the state (the DLS fast kernel: and the extras; the convergence kernel: the
    outputs from :data:`RES` on).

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
    par = casadi.SX.sym("params", PARAMS)
    pv = [par[i] for i in range(PARAMS)]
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
    tgt = pv[TARGET : TARGET + 16]
    pt = [tgt[3], tgt[7], tgt[11]]
    Rt = [tgt[0:3], tgt[4:7], tgt[8:11]]
    d = [p[i] - pt[i] for i in range(3)]
    dp = casadi.sqrt(dot(d, d))

    def m(i: int, j: int) -> Any:  # (R^T R_t)_ij
        return R[0][i] * Rt[0][j] + R[1][i] * Rt[1][j] + R[2][i] * Rt[2][j]

    w = [m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)]
    ang = casadi.atan2(casadi.sqrt(dot(w, w)) / 2.0, (m(0, 0) + m(1, 1) + m(2, 2) - 1.0) / 2.0)
    tol = pv[TOL]
    band = 1e-6 * tol + 1e-13
    converged = casadi.logic_and(dp < tol - band, ang < tol - band)
    open_ = casadi.logic_or(dp > tol + band, ang > tol + band)

    # operational error (ik_iterative._operational_error)
    r00, r10, r20, r21, r22 = R[0][0], R[1][0], R[2][0], R[2][1], R[2][2]
    cb = casadi.hypot(r00, r10)
    alpha = casadi.atan2(r10 / cb, r00 / cb)
    beta = casadi.atan2(-r20, cb)
    gamma = casadi.atan2(r21 / cb, r22 / cb)
    e_ang = [_wrap(pv[X_ANG] - alpha), _wrap(pv[X_ANG + 1] - beta), _wrap(pv[X_ANG + 2] - gamma)]
    e = [pt[0] - p[0], pt[1] - p[1], pt[2] - p[2], *e_ang]
    largest = casadi.fmax(casadi.fmax(casadi.fabs(e[3]), casadi.fabs(e[4])), casadi.fabs(e[5]))
    regular = casadi.logic_and(cb > EULER_COS_BETA_TOL * 1.001, largest < math.pi - 1e-9)
    base_ok = casadi.logic_and(open_, regular)
    ca_, sa_, sb = r00 / cb, r10 / cb, -r20
    outputs = [casadi.fmax(dp, ang), dp, ang]
    # what the damped tail reads, written by the DLS fast kernel: the outputs, then the damped
    # step's inputs (one slot per distinct non-constant node; constants stay in the tail's graph)
    extras: list[Any] = list(outputs)
    slots: dict[int, int] = {}

    def slot(v: Any) -> Any:
        v = casadi.SX(v)
        if v.is_constant():
            return v
        key = v.element_hash()
        if key not in slots:
            slots[key] = len(extras)
            extras.append(v)
        return slots[key]

    tokens = (
        [[slot(v) for v in row] for row in Jg],
        [slot(v) for v in e],
        [slot(v) for v in (ca_, sa_, sb, cb)],
    )
    ext = casadi.SX.sym("extra", len(extras))
    within: Any = 1.0
    for i in range(6):
        inside = casadi.logic_and(q[i] >= lower[i] - limit_tol, q[i] <= upper[i] + limit_tol)
        within = casadi.logic_and(within, inside)
    # the convergence test alone (the same expressions, so the same decision as a full kernel's)
    check = casadi.vertcat(*outputs, casadi.if_else(converged, 3.0, 1.0), within)
    check_fn = casadi.Function("ik_converged", [s, par], [check], _OPTIONS)

    def finish(
        dq: list[Any],
        ok: Any,
        damped: Any,
        not_proven: Any,
        outputs: list[Any] = outputs,
        converged: Any = converged,
    ) -> Any:
        """The state after the step ``dq`` when ``ok`` and it is a step.

        Without a step its ``q`` is not the iterate (the solver reads that from the input).
        """
        norm = casadi.sqrt(dot(dq, dq))
        max_step = pv[MAX_STEP]
        scale = casadi.if_else(norm > max_step, max_step / norm, 1.0)
        length = casadi.fmin(norm, max_step)
        step = casadi.logic_and(ok, length < math.inf)
        step = casadi.logic_and(step, length >= pv[STEP_TOL] * (1.0 + 1e-6))
        out = [x[Q + i] + dq[i] * scale for i in range(6)]
        code = casadi.if_else(
            step,
            -damped,
            casadi.if_else(converged, 3.0, casadi.if_else(not_proven, 1.0, 2.0)),
        )
        return casadi.vertcat(*out, *outputs, code)

    # ---- fast kernels: the undamped step, proven (DLS; Newton, its solve refined once)
    G = gram(Jg)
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
    L, diag, _ = chol_pivots(G)

    def solve_g(b: list[Any]) -> list[Any]:
        return chol_solve(L, diag, b)

    dq = solve_g(matvec_t(Jg, rhs))
    fast_fns = []
    for newton in (False, True):
        c2 = _NEWTON_BOUND * trace * up / down if newton else pv[C_DLS2] * up
        shifted = [[G[i][j] - (c2 if i == j else 0.0) for j in range(6)] for i in range(6)]
        _, _, pivots = chol_pivots(shifted)
        proven = c2 > 0.0
        for pivot in pivots:
            proven = casadi.logic_and(proven, pivot > 0.0)
        step = refine(Jg, rhs, dq, None, solve_g) if newton else dq
        out = finish(
            step,
            casadi.logic_and(base_ok, proven),
            0.0,
            casadi.logic_and(base_ok, casadi.logic_not(proven)),
        )
        if newton:
            fn = casadi.Function("ik_newton_iteration", [s, par], [out], _OPTIONS)
        else:
            fn = casadi.Function(
                "ik_fast_iteration", [s, par], [out, casadi.vertcat(*extras)], _OPTIONS
            )
        fast_fns.append(fn)

    # ---- damped kernel (DLS): the rule's step from sigma_min(J_a)^2
    dq_d, shown, damped = damped_step(Jg, e, (ca_, sa_, sb, cb), pv[DAMPING], pv[THRESHOLD])
    damped_out = finish(dq_d, casadi.logic_and(base_ok, shown), damped, 0.0)
    damped_fn = casadi.Function("ik_damped_iteration", [s, par], [damped_out], _OPTIONS)

    # ---- the damped tail: the same step at the fast kernel's iterate where it returned code 1
    # (so base_ok and not converged), from what that kernel wrote into the extras

    def untoken(v: Any) -> Any:
        return ext[v] if isinstance(v, int) else v

    J_t = [[untoken(v) for v in row] for row in tokens[0]]
    e_t, euler_t = [untoken(v) for v in tokens[1]], [untoken(v) for v in tokens[2]]
    dq_t, shown_t, damped_t = damped_step(J_t, e_t, euler_t, pv[DAMPING], pv[THRESHOLD])
    tail_out = finish(dq_t, shown_t, damped_t, 0.0, outputs=[ext[0], ext[1], ext[2]], converged=0.0)
    tail_fn = casadi.Function("ik_damped_tail", [s, par, ext], [tail_out], _OPTIONS)
    return fast_fns[0], fast_fns[1], damped_fn, check_fn, tail_fn


def prepare_function() -> Any:
    """The Function ``raw -> params``: the target's pose test and Euler ZYX angles.

    The test is :func:`~weldopt.kinematics.ik_scalar.pose_ok`'s, the angles
    ``weldopt.kinematics.ik_iterative._euler``'s, in the same operations (``atan2`` and the
    divisions give the same floats in C as in Python; ``cos(beta)`` comes from Python).
    """
    import casadi

    r = casadi.SX.sym("raw", RAW)
    v = [r[i] for i in range(RAW)]
    x0, y0, z0, p0, x1, y1, z1, p1, x2, y2, z2, p2, a, b, c, d = v[:16]
    s = p0 + p1 + p2
    # pose_ok's ``s - s == 0`` (s finite) without SX's simplification of ``s - s``
    ok = casadi.logic_and(
        casadi.fabs(s) < math.inf,
        casadi.fabs(a) + casadi.fabs(b) + casadi.fabs(c) + casadi.fabs(d - 1.0) <= 1e-9,
    )
    tol = ROTATION_TOL
    for t in (
        x0 * x0 + x1 * x1 + x2 * x2 - 1.0,
        y0 * y0 + y1 * y1 + y2 * y2 - 1.0,
        z0 * z0 + z1 * z1 + z2 * z2 - 1.0,
        x0 * y0 + x1 * y1 + x2 * y2,
        x0 * z0 + x1 * z1 + x2 * z2,
        y0 * z0 + y1 * z1 + y2 * z2,
        x0 * (y1 * z2 - y2 * z1) + x1 * (y2 * z0 - y0 * z2) + x2 * (y0 * z1 - y1 * z0) - 1.0,
    ):
        ok = casadi.logic_and(ok, casadi.logic_and(-tol <= t, t <= tol))
    cb = v[RAW_CB]
    angles = [
        casadi.atan2(x1 / cb, x0 / cb),
        casadi.atan2(-x2, cb),
        casadi.atan2(y2 / cb, z2 / cb),
    ]
    out = [*v[:16], *angles, *v[RAW_CB + 1 : RAW], casadi.if_else(ok, 1.0, 0.0)]
    return casadi.Function("ik_prepare", [r], [casadi.vertcat(*out)], _OPTIONS)


class IterationKernels:
    """The kernels of one robot and frame, bound to their vectors.

    Attributes:
        a: A state vector (:data:`SIZE` floats).
        b: The other.
        params: The parameter vector (:data:`PARAMS` floats), an input of every kernel.
        extras: The DLS fast kernel's second output, the damped tail's third input.
        calls: ``calls[kind][side]()`` evaluates the DLS fast (``kind`` 0), the damped (1), the
            Newton fast (2), the convergence (3, its outputs from :data:`RES` on) kernel or the
            damped tail (4) from ``a`` into ``b`` (``side`` 0) or from ``b`` into ``a`` (1).
    """

    def __init__(self, fast: Any, newton: Any, damped: Any, check: Any, tail: Any) -> None:
        self.a = np.zeros(SIZE)
        self.b = np.zeros(SIZE)
        self.states = (self.a, self.b)
        self.params = np.zeros(PARAMS)
        self.extras = np.zeros(fast.nnz_out(1))
        self.raw = np.zeros(RAW)
        self._keep: list[Any] = []  # the buffers and views must outlive their triggers
        buf, self.prepare = prepare_function().buffer()
        buf.set_arg(0, self.raw.data)
        buf.set_res(0, self.params.data)
        self._keep.append(buf)
        self.calls = tuple(
            tuple(
                self._bind(fn, src, dst, kind) for src, dst in ((self.a, self.b), (self.b, self.a))
            )
            for kind, fn in enumerate((fast, damped, newton, check, tail))
        )

    def _bind(self, fn: Any, src: np.ndarray, dst: np.ndarray, kind: int) -> Callable[[], None]:
        buf, trigger = fn.buffer()
        args = [src, self.params, self.extras][: fn.n_in()]
        res = [dst[RES:] if kind == 3 else dst, self.extras][: fn.n_out()]
        for i, v in enumerate(args):
            buf.set_arg(i, v.data)
        for i, v in enumerate(res):
            buf.set_res(i, v.data)
        self._keep += [buf, *res]
        return trigger  # type: ignore[no-any-return]


_cache: weakref.WeakKeyDictionary[Any, dict[tuple[int, str], IterationKernels | None]] = (
    weakref.WeakKeyDictionary()
)
_last = threading.local()
_build_lock = threading.Lock()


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
        kernels.a[:] = 0.0
        kernels.a[Q : Q + 6] = qc
        par = kernels.params
        par[:] = 0.0
        par[TARGET : TARGET + 16] = F.ravel()
        par[TOL] = 1.0
        par[MAX_STEP] = math.inf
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
    last = getattr(_last, "hit", None)  # this thread's last answer: one lookup less a solve
    if last is not None and last[0]() is robot and last[1] == frame:
        return last[2]  # type: ignore[no-any-return]
    try:
        per = _cache.get(robot)
    except TypeError:  # not weakly referenceable
        return None
    if per is None:
        per = _cache[robot] = {}
    key = (threading.get_ident(), frame)
    if key not in per:
        with _build_lock:  # one thread builds CasADi expressions at a time
            per[key] = _build(robot, frame)
    _last.hit = (weakref.ref(robot), frame, per[key])
    return per[key]
