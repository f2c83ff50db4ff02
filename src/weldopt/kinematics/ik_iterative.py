"""Iterative inverse kinematics through the differential model ("MGI par modele differentiel").

Newton or damped least squares on the operational coordinates ``X = (p, alpha, beta, gamma)``
(Euler ZYX), with the analytic or the numeric Jacobian of
:meth:`weldopt.kinematics.robot.Robot.jacobian`. It works for any table (not only the structure
the closed form solves) and is the solver to reuse wherever a pose must be reached from a nearby
configuration.

The solver takes the robot as a :class:`~weldopt.kinematics.ik_inputs.KinematicModel` (``fk``,
``operational``, ``jacobian``, ``limits``) and does not import :mod:`weldopt.kinematics.robot`,
which imports it (one-way dependency).

With the analytic Jacobian most iterations are taken by CasADi SX functions of the robot
(:mod:`weldopt.kinematics.ik_kernel`), which hand every iteration they cannot show to be the
rule's, and every stop but a clear convergence, back to the path written out here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from weldopt.core.rotations import EULER_COS_BETA_TOL, euler_zyx_rate_rows
from weldopt.errors import EulerSingularity, InputError
from weldopt.kinematics import ik_kernel
from weldopt.kinematics.ik_inputs import LIMIT_TOL, KinematicModel, check_frame, check_poses
from weldopt.kinematics.ik_scalar import pose_ok

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = ["ITERATIVE_STATUS", "IterativeIKResult", "solve_ik_iterative"]

ITERATIVE_STATUS = ("converged", "max_iterations", "stalled", "singular", "euler_singularity")
"""Status words of :class:`IterativeIKResult`; only ``"converged"`` has ``converged = True``."""


@dataclass(frozen=True)
class IterativeIKResult:
    """Result of :func:`solve_ik_iterative`.

    Attributes:
        q: ``(6,)`` last iterate [rad] (the solution when ``converged``).
        converged: Both residuals are below ``tol``. Never True otherwise.
        status: One of :data:`ITERATIVE_STATUS`.
        iterations: Number of Newton/DLS steps taken.
        residual: ``max(position_residual [m], orientation_residual [rad])`` at ``q``.
        position_residual: FK position error at ``q`` [m].
        orientation_residual: FK orientation error at ``q`` (rotation angle) [rad].
        within_limits: ``q`` is inside the joint position limits.
        method: ``"newton"`` or ``"dls"``.
        jacobian: ``"analytic"`` or ``"numeric"``.
        time: Wall time of the solve [s].
        history: ``(iterations + 1,)`` residual at each iterate, the first at ``q0``.
    """

    q: np.ndarray
    converged: bool
    status: str
    iterations: int
    residual: float
    position_residual: float
    orientation_residual: float
    within_limits: bool
    method: str
    jacobian: str
    time: float
    history: np.ndarray


_SIGMA_MARGIN = 1.01
"""The fast step needs ``sigma_min(J) > 1.01 singular_threshold`` (a margin over round-off)."""

_lapack: Any = None


def _lapack_module() -> Any:
    """``scipy.linalg.lapack``, imported on first use (its import takes most of a second)."""
    global _lapack
    if _lapack is None:
        from scipy.linalg import lapack

        _lapack = lapack
    return _lapack


_EYE6 = np.eye(6)
_INF = math.inf

_RES, _DP, _ANG, _CODE, _WITHIN = (
    ik_kernel.RES,
    ik_kernel.DP,
    ik_kernel.ANG,
    ik_kernel.CODE,
    ik_kernel.WITHIN,
)


def _kernels(robot: KinematicModel, frame: str) -> ik_kernel.IterationKernels | None:
    """The SX iteration kernels of the robot and frame (:mod:`weldopt.kinematics.ik_kernel`)."""
    return ik_kernel.iteration_kernels(robot, frame)


def _fast_step(
    J: np.ndarray, rhs: list[float], newton: bool, c2: float, spread: float
) -> np.ndarray | None:
    """``J^-1 rhs`` when the undamped step is proven to be the defined one, else None.

    The test is a Cholesky factorisation (LAPACK ``dpotrf``) of ``J^T J / c^2 - I``: it succeeds
    only if ``sigma_min(J) > c``. DLS (``newton`` False) damps nothing when ``sigma_min`` of the
    operational Jacobian is above its threshold: ``c2`` is that threshold squared (with a margin,
    times the bound on how much the Euler rate map can shrink it). Newton stops only when
    ``sigma_min < 1e-12 sigma_max``: ``c2 = 1e-12 |J|_F^2 spread`` (``spread`` bounds the rate
    map's condition) proves ``sigma_min > 1e-6 sigma_max``. Then one LU solve (``dgesv``).

    Args:
        J: ``(6, 6)`` Jacobian (not modified).
        rhs: The 6 right-hand sides.
        newton: Newton's test instead of the DLS one.
        c2: DLS: the squared bound on ``sigma_min``.
        spread: Newton: the factor on ``1e-12 |J|_F^2``.

    Returns:
        ``(6,)`` step [rad], or None (the caller takes the SVD path).
    """
    lapack = _lapack if _lapack is not None else _lapack_module()
    G = J.T.dot(J)
    if newton:
        c2 = 1e-12 * float(G.trace()) * spread
    if not c2 > 0.0 or not math.isfinite(c2):
        return None
    G *= 1.0 / c2
    G -= _EYE6
    _, info = lapack.dpotrf(G, overwrite_a=1, clean=0)
    if info != 0:
        return None
    _, _, x, info = lapack.dgesv(J, rhs)
    if info != 0 or not math.isfinite(sum(x.tolist())):
        return None
    return cast("np.ndarray", x)


def _svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``U, sigma, V^T`` of a ``(6, 6)`` matrix (LAPACK ``dgesvd``; numpy's on failure)."""
    U, sig, Vt, info = _lapack_module().dgesvd(J)
    if info != 0:
        U, sig, Vt = np.linalg.svd(J)
    return U, sig, Vt


def _pose_floats(T: object) -> list[float] | None:
    """The 16 entries of a float64 ``(4, 4)`` array that passes the pose test, else None."""
    if type(T) is np.ndarray and T.shape == (4, 4) and T.dtype == np.float64:
        v: list[float] = T.ravel().tolist()
        if pose_ok(v):
            return v
    return None


def _euler(v: list[float]) -> list[float]:
    """Euler ZYX angles of a pose's 16 entries (row-major), by ``euler_zyx``'s formulas."""
    cb = math.hypot(v[0], v[4])
    if cb < EULER_COS_BETA_TOL:
        raise EulerSingularity(cb, EULER_COS_BETA_TOL)
    return [
        math.atan2(v[4] / cb, v[0] / cb),
        math.atan2(-v[8], cb),
        math.atan2(v[9] / cb, v[10] / cb),
    ]


def _check_options(
    tol: Any,
    damping: Any,
    singular_threshold: Any,
    step_tol: Any,
    fd_step: Any,
    max_step: Any,
    max_iter: Any,
) -> None:
    """The options' checks one by one.

    Raises:
        InputError: The first option out of its range, named.
    """
    positive = (
        ("tol", tol),
        ("damping", damping),
        ("singular_threshold", singular_threshold),
        ("step_tol", step_tol),
        ("fd_step", fd_step),
    )
    for name, value in positive:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise InputError(f"{name} must be a positive finite number, got {value!r}")
    if max_step is not None and not (math.isfinite(max_step) and max_step > 0.0):
        raise InputError(f"max_step must be a positive finite number or None, got {max_step!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 0:
        raise InputError(f"max_iter must be an integer >= 0, got {max_iter!r}")


def _q0_list(q0: object) -> list[float]:
    """``q0`` as 6 floats, checked.

    Raises:
        InputError: Not numeric, not 6 values or not finite.
    """
    try:
        q = np.array(q0, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"q0 must be numeric, got {q0!r}") from None
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise InputError(f"q0 must be 6 finite joint values [rad], got shape {q.shape}")
    return cast("list[float]", q.tolist())


def _errors(rows: list[list[float]], pt: list[float], Rt: list[list[float]]) -> tuple[float, float]:
    """Position error [m] and rotation angle [rad] of a pose's rows against the target's.

    The angle of ``R^T R_t`` as :func:`~weldopt.core.rotations.rotation_angle` computes it
    (``atan2`` of the half norm of its skew part and of ``(trace - 1) / 2``), on floats.
    """
    (a00, a01, a02, x), (a10, a11, a12, y), (a20, a21, a22, z) = rows[0], rows[1], rows[2]
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = Rt
    dx, dy, dz = x - pt[0], y - pt[1], z - pt[2]
    dp = math.sqrt(dx * dx + dy * dy + dz * dz)
    # M = R^T R_t: M_ij = sum_k R_ki Rt_kj
    m00 = a00 * b00 + a10 * b10 + a20 * b20
    m11 = a01 * b01 + a11 * b11 + a21 * b21
    m22 = a02 * b02 + a12 * b12 + a22 * b22
    w0 = (a01 * b02 + a11 * b12 + a21 * b22) - (a02 * b01 + a12 * b11 + a22 * b21)  # M21 - M12
    w1 = (a02 * b00 + a12 * b10 + a22 * b20) - (a00 * b02 + a10 * b12 + a20 * b22)  # M02 - M20
    w2 = (a00 * b01 + a10 * b11 + a20 * b21) - (a01 * b00 + a11 * b10 + a21 * b20)  # M10 - M01
    sin = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) / 2.0
    cos = (m00 + m11 + m22 - 1.0) / 2.0
    return dp, math.atan2(sin, cos)


def _operational_error(rows: list[list[float]], X_target: list[float]) -> list[float]:
    """``X_target - X`` with the angle differences wrapped into ``[-pi, pi)``.

    ``X`` are the operational coordinates of the pose's rows (position, Euler ZYX by
    :func:`~weldopt.core.rotations.euler_zyx`'s formulas).

    Raises:
        EulerSingularity: The pose is at the Euler singularity.
    """
    (r00, _, _, x), (r10, _, _, y), (r20, r21, r22, z) = rows[0], rows[1], rows[2]
    cb = math.hypot(r00, r10)
    if cb < EULER_COS_BETA_TOL:
        raise EulerSingularity(cb, EULER_COS_BETA_TOL)
    beta = math.atan2(-r20, cb)
    alpha = math.atan2(r10 / cb, r00 / cb)
    gamma = math.atan2(r21 / cb, r22 / cb)
    two_pi = 2.0 * math.pi
    return [
        X_target[0] - x,
        X_target[1] - y,
        X_target[2] - z,
        (X_target[3] - alpha + math.pi) % two_pi - math.pi,
        (X_target[4] - beta + math.pi) % two_pi - math.pi,
        (X_target[5] - gamma + math.pi) % two_pi - math.pi,
    ]


def solve_ik_iterative(
    robot: KinematicModel,
    T: object,
    q0: object,
    *,
    jacobian: str = "analytic",
    method: str = "dls",
    tol: float = 1e-10,
    max_iter: int = 100,
    damping: float = 0.05,
    singular_threshold: float = 0.05,
    max_step: float | None = 0.5,
    step_tol: float = 1e-14,
    fd_step: float = 1e-6,
    frame: str = "flange",
) -> IterativeIKResult:
    """Iterative IK through the differential model ``dX = J(q) dq`` (the course's method).

    ``X = (p, alpha, beta, gamma)`` are the operational coordinates (position, Euler ZYX
    angles). Each iteration computes ``e = X_target - X(q)`` (angle differences wrapped into
    ``[-pi, pi)``) and a step ``dq``:

    * ``newton``: ``dq = J^-1 e``; stops with status ``"singular"`` when
      ``sigma_min(J) < 1e-12 sigma_max(J)``;
    * ``dls`` (damped least squares): ``dq = J^T (J J^T + lambda^2 I)^-1 e`` with the damping
      switched on only near singularities (Nakamura and Hanafusa's schedule) and scaled by the
      error (so that convergence stays fast when the solution itself is near a singularity):
      ``lambda^2 = damping^2 (1 - (sigma_min / singular_threshold)^2) min(1, |e|)`` when
      ``sigma_min < singular_threshold``, else 0 (Newton away from singularities).

    The step is scaled down to a norm of ``max_step`` [rad] if longer. Convergence is judged on
    the true FK errors, not on ``e``: position error [m] and rotation angle [rad] both below
    ``tol``. A result with ``converged = False`` is never a solution.

    Args:
        robot: The robot.
        T: ``(4, 4)`` target ``T_0_6`` (or ``T_0_tcp`` with ``frame="tcp"``).
        q0: ``(6,)`` initial configuration [rad].
        jacobian: ``"analytic"`` (Pinocchio + Euler rates) or ``"numeric"`` (central
            differences with step ``fd_step``), see :meth:`Robot.jacobian`.
        method: ``"newton"`` or ``"dls"``.
        tol: Convergence tolerance on both residuals [m] and [rad].
        max_iter: Maximum number of steps.
        damping: Largest DLS damping ``lambda`` (units of ``J``).
        singular_threshold: Smallest singular value of ``J`` below which DLS damps.
        max_step: Largest joint step norm [rad], or None for full steps.
        step_tol: A step shorter than this [rad] without convergence ends with ``"stalled"``.
        fd_step: Finite-difference step for the numeric Jacobian [rad].
        frame: ``"flange"`` or ``"tcp"``.

    Returns:
        The result; ``status`` is one of :data:`ITERATIVE_STATUS`.

    Raises:
        InputError: Malformed target, ``q0`` or option.
        EulerSingularity: The target orientation itself is at ``beta = +-pi/2``, where the
            Euler ZYX coordinates are undefined (an iterate reaching it ends with the status
            ``"euler_singularity"`` instead).
    """
    t_start = time.perf_counter()
    if jacobian not in ("analytic", "numeric"):
        raise InputError(f"unknown Jacobian {jacobian!r}; choose 'analytic' or 'numeric'")
    if method not in ("newton", "dls"):
        raise InputError(f"unknown method {method!r}; choose 'newton' or 'dls'")
    # the common case, float options within their ranges, in one test (about 1 us less than
    # the checks one by one, which word the error otherwise)
    if not (
        type(tol) is float
        and type(damping) is float
        and type(singular_threshold) is float
        and type(step_tol) is float
        and type(fd_step) is float
        and 0.0 < tol < _INF
        and 0.0 < damping < _INF
        and 0.0 < singular_threshold < _INF
        and 0.0 < step_tol < _INF
        and 0.0 < fd_step < _INF
        and (max_step is None or (type(max_step) is float and 0.0 < max_step < _INF))
        and type(max_iter) is int
        and max_iter >= 0
    ):
        _check_options(tol, damping, singular_threshold, step_tol, fd_step, max_step, max_iter)
    frame = check_frame(frame)
    analytic = jacobian == "analytic"
    newton = method == "newton"
    c_dls2 = (_SIGMA_MARGIN * singular_threshold) ** 2
    check_below = math.sqrt(tol)
    kernels = _kernels(robot, frame) if analytic else None
    v: list[float] | None = None  # the target's 16 floats (for the solver's own path)
    X_angles: list[float] | None = None  # its Euler angles (the same)
    cb = 1.0
    prepared = False
    # the kernels' parameters from TOL on (ik_kernel)
    settings = (
        tol,
        c_dls2,
        _INF if max_step is None else max_step,
        step_tol,
        damping,
        singular_threshold,
    )
    if (
        kernels is not None
        and type(T) is np.ndarray
        and T.shape == (4, 4)
        and T.dtype == np.float64
    ):
        # the pose test and the target's Euler angles by the kernels' prepare function, which
        # also fills their parameter vector (about 2 us less than pose_ok and _euler)
        cb = math.hypot(T.item(0), T.item(4))
        raw = kernels.raw
        raw[0:16] = T.reshape(16)
        raw[ik_kernel.RAW_CB :] = (cb, *settings)
        kernels.prepare()
        prepared = kernels.params.item(ik_kernel.POSE_OK) != 0.0
    if not prepared:
        v = _pose_floats(T)
        if v is None:  # the full check words the error (or accepts what the fast test did not)
            A, _ = check_poses(T)
            if A.shape[0] != 1 or np.ndim(cast("npt.ArrayLike", T)) != 2:
                raise InputError(
                    f"T must have shape (4, 4), got {np.shape(cast('npt.ArrayLike', T))}"
                )
            v = A[0].ravel().tolist()
    qv = None
    if type(q0) is np.ndarray and q0.shape == (6,) and q0.dtype == np.float64:
        qv = q0.tolist()
    if qv is None or not math.isfinite(sum(qv)):
        qv = _q0_list(q0)  # the full conversion and checks word the error
    if prepared:  # _euler's test for the target itself
        if cb < EULER_COS_BETA_TOL:
            raise EulerSingularity(cb, EULER_COS_BETA_TOL)
    else:
        assert v is not None
        X_angles = _euler(v)  # raises EulerSingularity for the target itself
    q: np.ndarray
    if kernels is not None:
        kernels.a[0:6] = qv
        if not prepared:
            assert X_angles is not None and v is not None
            kernels.params[:] = [*v, *X_angles, *settings, 1.0]
    else:
        q = np.array(qv)
    pose_jacobian: Any = None
    damped = False  # DLS damped the previous step
    history: list[float] = []
    status = "max_iterations"
    it = 0
    within: bool | None = None
    side = 0  # the kernels' state vector that holds q: kernels.a (0) or kernels.b (1)
    kernel_on = kernels is not None
    while True:
        if kernel_on and kernels is not None:
            # the SX kernels take the iterations they can prove (ik_kernel): until one hands
            # the iterate back (code 1: not proven, 2: hand back) or converges (3)
            calls, states = kernels.calls, kernels.states
            kind = 2 if newton else 1 if damped else 0
            code = 2.0
            check = False
            while it < max_iter:
                if check:  # likely converged: the convergence kernel alone first (ik_kernel)
                    calls[3][side]()
                    out = states[1 - side]
                    code = out.item(_CODE)
                    if code == 3.0:
                        within = out.item(_WITHIN) != 0.0
                        break
                calls[kind][side]()
                out = states[1 - side]
                code = out.item(_CODE)
                if code == 1.0 and kind == 0:
                    # not proven: the damped step at the same iterate (the rule's SVD step),
                    # by the damped tail from what the fast kernel wrote (its J_g, e, errors)
                    kind = 1
                    calls[4][side]()
                    out = states[1 - side]
                    code = out.item(_CODE)
                if code <= 0.0:  # a step (-1: damped)
                    res = out.item(_RES)
                    history.append(res)
                    it += 1
                    side = 1 - side
                    # the residual at the iterate before the step below sqrt(tol): the
                    # convergence is quadratic, this iterate is then most likely converged
                    check = res < check_below
                    if not newton:
                        kind = 1 if code else 0
                else:
                    break
            q = states[side][0:6].copy()
            if code == 3.0:  # converged, both errors below tol - band (see ik_kernel)
                dp, ang = out.item(_DP), out.item(_ANG)
                history.append(out.item(_RES))
                status = "converged"
                break
            damped = kind == 1
            kernel_on = False  # this iterate by the solver's own path
        if pose_jacobian is None:
            pose_jacobian = robot.pose_jacobian_function(frame)
            if v is None or X_angles is None:  # prepared by the kernels
                assert kernels is not None
                v = cast("np.ndarray", T).ravel().tolist()
                X_angles = kernels.params[ik_kernel.X_ANG : ik_kernel.X_ANG + 3].tolist()
            pt = [v[3], v[7], v[11]]
            Rt = [v[0:3], v[4:7], v[8:11]]
            X_target = pt + X_angles
        F, Jg = pose_jacobian(q)
        rows = F.tolist()
        dp, ang = _errors(rows, pt, Rt)
        history.append(max(dp, ang))
        if dp < tol and ang < tol:
            status = "converged"
            break
        if it >= max_iter:
            status = "max_iterations"
            break
        try:
            e = _operational_error(rows, X_target)
            if not analytic:
                J = robot.jacobian(q, method="numeric", step=fd_step, frame=frame)
        except EulerSingularity:
            status = "euler_singularity"
            break
        dq = None
        if damped:  # damped at the previous iterate: most likely again, skip the fast test
            pass
        elif analytic:
            # J_a = diag(I, E^-1) J_g: J_a dq = e is J_g dq = (e_p, E e_angles), and the
            # singular values of J_a are those of J_g within sqrt(1 -+ |sin beta|)
            (r00, _, _, _), (r10, _, _, _), (r20, _, _, _) = rows[0], rows[1], rows[2]
            cb = math.hypot(r00, r10)
            ca, sa, sb = r00 / cb, r10 / cb, -r20
            ea, eb, eg = e[3], e[4], e[5]
            rhs = [e[0], e[1], e[2], -sa * eb + ca * cb * eg, ca * eb + sa * cb * eg, ea - sb * eg]
            up, down = 1.0 + abs(sb), 1.0 - abs(sb)
            dq = _fast_step(Jg, rhs, method == "newton", c_dls2 * up, up / down)
        else:
            dq = _fast_step(J, e, method == "newton", c_dls2, 1.0)
        if dq is None:  # near a singularity (or not proven far from one): the SVD, as defined
            if analytic:
                J = euler_zyx_rate_rows(Jg, rows)
            U, sig, Vt = _svd(J)
            if method == "newton":
                if not sig[-1] >= 1e-12 * sig[0]:
                    status = "singular"
                    break
                gain = 1.0 / sig
            else:
                smin = sig[-1]
                lam2 = 0.0
                damped = smin < singular_threshold
                if damped:
                    lam2 = damping**2 * (1.0 - (smin / singular_threshold) ** 2)
                    lam2 *= min(1.0, math.sqrt(sum(x * x for x in e)))
                gain = sig / (sig**2 + lam2)
                if not math.isfinite(sum(gain.tolist())):
                    status = "singular"
                    break
            dq = Vt.T.dot(gain * U.T.dot(e))
        norm = math.hypot(*dq.tolist())
        if max_step is not None and norm > max_step:
            dq *= max_step / norm
            norm = max_step
        if not math.isfinite(norm):
            status = "singular"
            break
        if norm < step_tol:
            status = "stalled"
            break
        q = q + dq
        it += 1
        if kernels is not None:  # back to the kernels from the new iterate
            kernels.states[side][0:6] = q
            kernel_on = True
    if within is None:
        lower, upper = robot.limits.position_lower.tolist(), robot.limits.position_upper.tolist()
        within = all(
            lo - LIMIT_TOL <= x <= hi + LIMIT_TOL
            for x, lo, hi in zip(q.tolist(), lower, upper, strict=True)
        )
    converged = status == "converged"
    # the frozen dataclass's fields set at once (its __init__ sets them one by one)
    result = object.__new__(IterativeIKResult)
    q.setflags(write=False)  # q is the solver's own array (readonly() without its asarray)
    hist = np.array(history)
    hist.setflags(write=False)
    result.__dict__.update(
        q=q,
        converged=converged,
        status=status,
        iterations=it,
        residual=max(dp, ang),
        position_residual=dp,
        orientation_residual=ang,
        within_limits=within,
        method=method,
        jacobian=jacobian,
        time=time.perf_counter() - t_start,
        history=hist,
    )
    return result
