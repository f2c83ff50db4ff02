"""Independent verification of a sampled trajectory, from its samples alone.

Nothing here uses the time law that produced the trajectory: joint velocities, accelerations and
jerks are recomputed by finite differences of the sampled positions ``q_k``, the TCP from
forward kinematics of those positions.

Finite differences and the sampling tolerance
---------------------------------------------
With ``h = dt`` the differences used are::

    D1_k   = (q_{k+1} - q_{k-1}) / (2 h)                        velocity at t_k
    D2_k   = (q_{k+1} - 2 q_k + q_{k-1}) / h^2                  acceleration at t_k
    D3_k+½ = (q_{k+2} - 3 q_{k+1} + 3 q_k - q_{k-1}) / h^3      jerk at t_k + h/2

By the Peano kernel theorem each is a weighted mean of the true derivative over the stencil, with
a non-negative kernel of integral one (a box, a hat and a quadratic B-spline): for any C2
trajectory with a bounded jerk, ``|D1| <= max|qd|``, ``|D2| <= max|qdd|``, ``|D3| <= max|qddd|``
over the stencil. Sampling cannot make a trajectory that respects its limits appear to violate
them (finite differences only smooth narrow peaks), so no percent-level allowance is needed.
What remains is noise in the sampled positions themselves: ruckig integrates its phase-boundary
states in double precision and the profile pieces meet to ~1e-13 rad, and the n-th difference
amplifies a position error ``e`` to at most ``2^n e / dt^n``. The check allows positions to be
off by :data:`POSITION_NOISE` = 1e-12 rad (times ``max(1, max|q|)``), i.e. a floor
``2^n POSITION_NOISE / dt^n`` (:func:`noise_floor`: ~4e-6 of a 100 rad/s^3 jerk limit at
``dt`` = 4 ms, 2e-4 at 1 ms; at sub-millisecond ``dt`` a jerk check from positions is
noise-limited), plus a relative tolerance :data:`SAMPLING_RTOL` = 1e-6 for the precision of the
time law (measured excess on the bundled seams: < 1e-8). A ratio above
``1 + SAMPLING_RTOL + floor / limit`` is a real violation.

The same argument bounds how far the stored ``qd`` and ``qdd`` columns may differ from the
differences of ``q`` when the jerk is within its limit ``j``: ``|qd_k - D1_k| <= j h^2 / 6`` and
``|qdd_k - D2_k| <= j h / 3`` (the box and hat kernels' second and first moments); a larger
difference means the columns do not belong to the positions (``*_consistency``).

The trajectory is taken to be at rest before its first and after its last sample (the robot
starts and ends standing still), so a trajectory that starts moving shows as a violation;
``at_rest_ends=False`` uses interior differences only.

Joint torques
-------------
The actuator torque at every sample is the inverse dynamics of the sampled state,
``tau_k = M(q_k) qdd_k + C(q_k, qd_k) qd_k + g(q_k)`` (Pinocchio's RNEA through
:func:`weldopt.planning.checks.torques.joint_torques`), with the robot file's gravity and link inertias; the
tool's mass is part of the last link's (the bundled ``simsys6`` puts its 1.5 kg torch there: the
task's ``[tool]`` sets only the TCP frame). The motion is free: the planned TCP touches the plate
without pressing it, so no contact force enters. ``qd_k`` and ``qdd_k`` are the trajectory's
stored columns, which the consistency checks above tie to the positions. ``|tau_k|`` over each
joint's effort limit is the ``torque`` ratio; above ``1 + rtol`` it is a violation naming the
joint, the time and the torque [N m]. The check is at the samples (every ``dt``), not between
them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from weldopt.core.reductions import column_max, column_min
from weldopt.core.tolerances import LIMIT_SLACK
from weldopt.core.workpiece import TORCH_SIDE_TOL, torch_side_violations
from weldopt.errors import InputError
from weldopt.planning.checks.torques import joint_torques
from weldopt.planning.checks.verification import Verification, Violation
from weldopt.planning.timing.tcp_path import (
    STEADY_ACCEL,
    STEADY_BAND,
    STEADY_MIN_RUN,
    WRONG_PLATEAU_MIN_TIME,
    plateaus,
    segment_distances,
    steady_mask,
    tcp_speed,
)

if TYPE_CHECKING:
    from weldopt.core.seam import SeamSamples
    from weldopt.core.trajectory import Trajectory
    from weldopt.core.workpiece import Workpiece
    from weldopt.kinematics.limits import JointLimits
    from weldopt.kinematics.positioner import Positioner
    from weldopt.kinematics.robot import Robot

__all__ = [
    "Violation",
    "Verification",
    "verify_trajectory",
    "finite_differences",
    "noise_floor",
    "POSITION_NOISE",
    "SAMPLING_RTOL",
    "SPEED_RTOL",
    "SEAM_TOL",
    "POSITION_TOL",
    "STEADY_ACCEL",
    "STEADY_MIN_RUN",
    "STEADY_BAND",
    "WRONG_PLATEAU_MIN_TIME",
    "tcp_speed",
]

SAMPLING_RTOL = 1e-6
"""Relative tolerance on every limit ratio (besides the noise floor); see the module docstring."""

POSITION_NOISE = 1e-12
"""Error the sampled positions may carry, times ``max(1, max|q|)`` [rad] (module docstring)."""

SPEED_RTOL = 1e-3
"""Largest accepted relative TCP speed error in the steady part of the weld (0.1 %)."""

SEAM_TOL = 1e-4
"""Largest accepted distance of a weld-phase TCP point from the seam polyline [m] (it includes
the chord error of the polyline through the samples on arcs, ``step^2 / (8 R)``)."""

POSITION_TOL = LIMIT_SLACK
"""Slack on the joint position limits [rad] (:data:`weldopt.core.tolerances.LIMIT_SLACK`)."""


_QUANTITIES = ("velocity", "acceleration", "jerk")
_PRIORITY = (
    "position",
    "velocity",
    "acceleration",
    "jerk",
    "torque",
    "torch_side",
    "tcp_speed",
    "seam_error",
    "velocity_consistency",
    "acceleration_consistency",
)
"""Order of :attr:`Verification.violations`: joint limits first, then the TCP, then consistency."""


def noise_floor(q_scale: float, dt: float, order: int) -> float:
    """Allowance of the ``order``-th difference for position noise (module docstring).

    Args:
        q_scale: Largest ``|q|`` of the trajectory [rad].
        dt: Sampling period [s].
        order: 1, 2 or 3.

    Returns:
        ``2^order * POSITION_NOISE * max(q_scale, 1) / dt^order`` [rad/s^order].
    """
    return 2.0**order * POSITION_NOISE * max(q_scale, 1.0) / dt**order


def finite_differences(
    q: np.ndarray, dt: float, at_rest_ends: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration and jerk of sampled positions (module docstring).

    Args:
        q: ``(K, n)`` positions sampled every ``dt`` [rad].
        dt: Sampling period [s].
        at_rest_ends: Extend the samples as standing still before the first and after the last.

    Returns:
        ``D1 (K, n)`` at the samples, ``D2 (K, n)`` at the samples, and ``D3`` at the midpoints:
        ``(K + 3, n)`` at ``t_k + dt/2`` for ``k = -2 .. K`` with ``at_rest_ends``, else
        ``(K - 3, n)`` for ``k = 1 .. K - 3``. Without ``at_rest_ends`` the first and last rows of
        ``D1`` and ``D2`` are one-sided copies of their neighbours.
    """
    q = np.asarray(q, dtype=float)
    if at_rest_ends:
        qp = np.concatenate([np.repeat(q[:1], 3, axis=0), q, np.repeat(q[-1:], 3, axis=0)])
        c = slice(3, 3 + len(q))
        d1 = (qp[4 : 4 + len(q)] - qp[2 : 2 + len(q)]) / (2.0 * dt)
        d2 = (qp[4 : 4 + len(q)] - 2.0 * qp[c] + qp[2 : 2 + len(q)]) / dt**2
        d3 = (qp[3:] - 3.0 * qp[2:-1] + 3.0 * qp[1:-2] - qp[:-3]) / dt**3
        return d1, d2, d3
    d1 = np.empty_like(q)
    d2 = np.empty_like(q)
    d1[1:-1] = (q[2:] - q[:-2]) / (2.0 * dt)
    d2[1:-1] = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / dt**2
    d1[0], d1[-1], d2[0], d2[-1] = d1[1], d1[-2], d2[1], d2[-2]
    d3 = (q[3:] - 3.0 * q[2:-1] + 3.0 * q[1:-2] - q[:-3]) / dt**3
    return d1, d2, d3


def verify_trajectory(
    robot: Robot,
    trajectory: Trajectory,
    samples: SeamSamples | np.ndarray | None = None,
    speed: float | None = None,
    frame: str = "tcp",
    *,
    workpiece: Workpiece | None = None,
    steady: Sequence[tuple[float, float]] | None = None,
    rtol: float = SAMPLING_RTOL,
    speed_rtol: float = SPEED_RTOL,
    seam_tol: float = SEAM_TOL,
    at_rest_ends: bool = True,
    torques: bool = True,
    tcp: np.ndarray | None = None,
    positioner: Positioner | None = None,
) -> Verification:
    """Check a sampled trajectory against the robot's limits and the seam, from its samples alone.

    Args:
        robot: The robot (its limits and FK).
        trajectory: The trajectory; its ``q`` is what is checked (``qd``/``qdd`` only for
            consistency with ``q``).
        samples: The seam (:class:`~weldopt.core.seam.SeamSamples` or ``(N, 3)`` points [m]) for the
            position error of the weld-phase TCP; ``None`` skips it.
        speed: The travel speed [m/s] for the TCP speed error; ``None`` skips it.
        frame: The robot frame on the seam (``"tcp"``).
        workpiece: When given, the TCP must stay on the torch side of its plane (nominal, without
            its motion) outside the weld phase, within
            :data:`weldopt.core.workpiece.TORCH_SIDE_TOL`.
        steady: ``(t0, t1)`` windows [s] of the constant-speed weld (e.g.
            :attr:`weldopt.planning.seam.timeline.TimedPlan.cruise_windows`); default: detected from the TCP
            speed (:data:`STEADY_ACCEL`, :data:`STEADY_MIN_RUN`).
        rtol: Relative tolerance on the limit ratios (:data:`SAMPLING_RTOL`).
        speed_rtol: Accepted relative TCP speed error (:data:`SPEED_RTOL`).
        seam_tol: Accepted distance from the seam [m] (:data:`SEAM_TOL`).
        at_rest_ends: Treat the robot as standing still before and after the trajectory.
        torques: Check the joint torques (inverse dynamics of every sample, with gravity and
            the link and tool inertias) against the effort limits (module docstring).
        tcp: ``(K, 4, 4)`` the poses of ``trajectory.q`` (``frame``'s, by either FK) when the
            caller has them already (:attr:`weldopt.planning.seam.timeline.TimedPlan.tcp`); default: computed.
            On a positioner pass the TCP in the table frame
            (:attr:`~weldopt.planning.seam.timeline.TimedPlan.tcp_part`): the speed, the seam
            error and the plate are then the part's.
        positioner: The positioner whose axes ``trajectory.e`` moves: they are checked against
            its limits like the arm's joints (the ratios are ``(6 + n,)``; violations name
            ``e1..en``).

    Returns:
        The verification (``.ok``, ``.violations``, ratios and errors).

    Raises:
        InputError: Fewer than 4 samples, a non-uniform grid, a joint count other than the
            robot's, or ``tcp`` not of shape ``(K, 4, 4)``.
    """
    t = np.asarray(trajectory.t, dtype=float)
    q = np.asarray(trajectory.q, dtype=float)
    K = len(t)
    if K < 4:
        raise InputError(f"verification needs at least 4 samples, got {K}")
    if q.shape != (K, robot.nq):
        raise InputError(f"trajectory.q must be ({K}, {robot.nq}), got {q.shape}")
    lim = robot.limits
    if positioner is not None:
        from weldopt.kinematics.positioner import stacked_limits

        if trajectory.n_external != positioner.n:
            raise InputError(
                f"the trajectory has {trajectory.n_external} positioner axes, the positioner "
                f"{positioner.n}"
            )
        q = np.asarray(trajectory.x, dtype=float)
        lim = stacked_limits(robot.limits, positioner)
    if tcp is not None and np.shape(tcp) != (K, 4, 4):
        raise InputError(f"tcp must be ({K}, 4, 4), the poses of the samples; got {np.shape(tcp)}")
    steps = np.diff(t)
    dt = float(steps.mean())
    if np.abs(steps - dt).max() > 1e-9 * max(dt, 1.0):
        raise InputError("the trajectory is not sampled on a uniform grid")
    violations: list[Violation] = []
    d1, d2, d3 = finite_differences(q, dt, at_rest_ends)
    ratios, tolerance = _limit_ratios(lim, t, q, (d1, d2, d3), dt, rtol, at_rest_ends, violations)
    pos_margin = _position_margin(lim, t, q, violations)
    cons_v, cons_a = _consistency(
        lim, trajectory, t, q, d1, d2, dt, rtol, at_rest_ends, violations
    )
    weld = np.asarray(trajectory.phase) == "weld"
    need_fk = np.any(weld) and (samples is not None or speed is not None) or workpiece is not None
    tcp_max, speed_err, n_steady, seam_err, plane_min = 0.0, None, 0, None, None
    if need_fk:
        # the positions gathered once: the checks below read them row by row
        p = np.ascontiguousarray(
            (robot.fk(q[:, :6], frame) if tcp is None else np.asarray(tcp))[:, :3, 3]
        )
        v = tcp_speed(p, dt)
        if at_rest_ends:
            v[0] = np.linalg.norm(p[1] - p[0]) / (2.0 * dt)
            v[-1] = np.linalg.norm(p[-1] - p[-2]) / (2.0 * dt)
        if np.any(weld):
            tcp_max = float(v[weld].max())
        if speed is not None and np.any(weld):
            speed_err, n_steady = _speed_error(
                t, v, weld, speed, steady, dt, speed_rtol, violations
            )
        if samples is not None and np.any(weld):
            seam_err = _seam_error(t, p, weld, samples, seam_tol, violations)
        if workpiece is not None and np.any(~weld):
            plane_min = _torch_side(t, p, weld, workpiece, violations)
    torque = _torques(robot, trajectory, t, rtol, violations) if torques else None
    violations.sort(key=lambda x: (_PRIORITY.index(x.quantity), -x.ratio))
    for arr in (*ratios.values(), pos_margin):
        arr.setflags(write=False)
    return Verification(
        dt=dt,
        n_samples=K,
        velocity_ratio=ratios["velocity"],
        acceleration_ratio=ratios["acceleration"],
        jerk_ratio=ratios["jerk"],
        position_margin=pos_margin,
        tolerance=tolerance,
        velocity_consistency=cons_v,
        acceleration_consistency=cons_a,
        tcp_speed_max=tcp_max,
        tcp_speed_error=speed_err,
        steady_samples=n_steady,
        seam_error=seam_err,
        min_plane_distance=plane_min,
        violations=tuple(violations),
        **(torque or {}),
    )


def _limit_ratios(
    lim: JointLimits,
    t: np.ndarray,
    q: np.ndarray,
    diffs: tuple[np.ndarray, np.ndarray, np.ndarray],
    dt: float,
    rtol: float,
    at_rest_ends: bool,
    violations: list[Violation],
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Velocity, acceleration and jerk by finite differences against the limits.

    Returns ``({quantity: (6,) max ratio}, {quantity: allowed ratio - 1})`` and appends the
    violations.
    """
    K = len(t)
    q_scale = float(np.abs(q).max())
    if at_rest_ends:
        t3 = t[0] + (np.arange(-2, K + 1) + 0.5) * dt
        s3 = np.clip(np.arange(-2, K + 1), 0, K - 1)
    else:
        t3 = t[1 : K - 2] + 0.5 * dt
        s3 = np.arange(1, K - 2)
    tolerance: dict[str, float] = {}
    ratios: dict[str, np.ndarray] = {}
    for order, (name, d) in enumerate(zip(_QUANTITIES, diffs, strict=True), start=1):
        limit = getattr(lim, name)
        r = np.abs(d) / limit  # (M, 6)
        ratios[name] = column_max(r)
        floor = noise_floor(q_scale, dt, order)
        allowed = 1.0 + rtol + floor / limit  # (6,)
        tolerance[name] = float((allowed - 1.0).max())
        for j in np.flatnonzero(ratios[name] > allowed).tolist():  # (a NaN column: none)
            k = int(np.argmax(r[:, j]))  # the first largest
            if r[k, j] > allowed[j]:
                sample = int(s3[k]) if order == 3 else k
                time = float(t3[k]) if order == 3 else float(t[k])
                violations.append(
                    Violation(
                        name, j, float(r[k, j]), float(abs(d[k, j])), float(limit[j]), sample, time
                    )
                )
    return ratios, tolerance


def _position_margin(
    lim: JointLimits, t: np.ndarray, q: np.ndarray, violations: list[Violation]
) -> np.ndarray:
    """``(6,)`` (``(6 + n,)``) smallest distance to a position limit [rad]; appends the violations."""
    lo = q - lim.position_lower
    hi = lim.position_upper - q
    margin = np.minimum(lo, hi)
    pos_margin = column_min(margin)
    for j in range(q.shape[1]):
        if pos_margin[j] < -POSITION_TOL:
            k = int(np.argmin(margin[:, j]))
            bound = lim.position_lower[j] if lo[k, j] < hi[k, j] else lim.position_upper[j]
            over = -float(margin[k, j])
            violations.append(
                Violation(
                    "position",
                    j,
                    1.0 + over / max(abs(bound), 1.0),
                    float(q[k, j]),
                    float(bound),
                    k,
                    float(t[k]),
                )
            )
    return pos_margin


def _consistency(
    lim: JointLimits,
    trajectory: Trajectory,
    t: np.ndarray,
    q: np.ndarray,
    d1: np.ndarray,
    d2: np.ndarray,
    dt: float,
    rtol: float,
    at_rest_ends: bool,
    violations: list[Violation],
) -> tuple[np.ndarray, np.ndarray]:
    """The stored ``qd``, ``qdd`` against the differences of ``q``, over their bounds.

    Returns the ``(6,)`` largest of each (appends the violations).
    """
    q_scale = float(np.abs(q).max())
    qd = np.asarray(trajectory.xd if q.shape[1] > 6 else trajectory.qd, dtype=float)
    qdd = np.asarray(trajectory.xdd if q.shape[1] > 6 else trajectory.qdd, dtype=float)
    interior = slice(None) if at_rest_ends else slice(1, -1)
    bound_v = lim.jerk * dt**2 / 6.0 * (1.0 + rtol) + noise_floor(q_scale, dt, 1)
    bound_a = lim.jerk * dt / 3.0 * (1.0 + rtol) + noise_floor(q_scale, dt, 2)
    diff_v, diff_a = qd - d1, qdd - d2
    cons_v = np.abs(diff_v)[interior] / bound_v
    cons_a = np.abs(diff_a)[interior] / bound_a
    offset = 0 if at_rest_ends else 1
    peaks = []
    for name, c, diff, bound in (
        ("velocity_consistency", cons_v, diff_v, bound_v),
        ("acceleration_consistency", cons_a, diff_a, bound_a),
    ):
        peak = column_max(c)
        peaks.append(peak)
        for j in np.flatnonzero(peak > 1.0).tolist():  # (a NaN column: none)
            k = int(np.argmax(c[:, j]))  # the first largest
            if c[k, j] > 1.0:
                kk = k + offset
                violations.append(
                    Violation(
                        name,
                        j,
                        float(c[k, j]),
                        float(abs(diff[kk, j])),
                        float(bound[j]),
                        kk,
                        float(t[kk]),
                    )
                )
    return peaks[0], peaks[1]


def _speed_error(
    t: np.ndarray,
    v: np.ndarray,
    weld: np.ndarray,
    speed: float,
    steady: Sequence[tuple[float, float]] | None,
    dt: float,
    speed_rtol: float,
    violations: list[Violation],
) -> tuple[float | None, int]:
    """Largest relative TCP speed error over the steady weld, and the steady sample count."""
    if not (math.isfinite(speed) and speed > 0.0):
        raise InputError(f"speed must be a positive finite number [m/s], got {speed!r}")
    m = steady_mask(weld, v, speed, t, steady, dt)
    n_steady = int(m.sum())
    if steady is None:
        for a, b in plateaus(weld, v, speed, dt)[1]:
            k = (a + b) // 2
            level = float(np.median(v[a:b]))
            violations.append(
                Violation(
                    "tcp_speed",
                    -1,
                    abs(level - speed) / speed / speed_rtol,
                    level,
                    float(speed),
                    k,
                    float(t[k]),
                )
            )
    speed_err = None
    if n_steady:
        err = np.abs(v[m] - speed) / speed
        speed_err = float(err.max())
        if speed_err > speed_rtol:
            k = int(np.flatnonzero(m)[np.argmax(err)])
            violations.append(
                Violation(
                    "tcp_speed",
                    -1,
                    speed_err / speed_rtol,
                    float(v[k]),
                    float(speed),
                    k,
                    float(t[k]),
                )
            )
    return speed_err, n_steady


def _seam_error(
    t: np.ndarray,
    p: np.ndarray,
    weld: np.ndarray,
    samples: SeamSamples | np.ndarray,
    seam_tol: float,
    violations: list[Violation],
) -> float:
    """Largest distance of a weld-phase TCP point from the seam polyline [m]."""
    poly = np.asarray(samples.p if hasattr(samples, "p") else samples, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 3:
        raise InputError(f"samples must be SeamSamples or (N, 3) points, got shape {poly.shape}")
    dist = segment_distances(p[weld], poly)
    seam_err = float(dist.max())
    if seam_err > seam_tol:
        k = int(np.flatnonzero(weld)[np.argmax(dist)])
        violations.append(
            Violation("seam_error", -1, seam_err / seam_tol, seam_err, seam_tol, k, float(t[k]))
        )
    return seam_err


def _torch_side(
    t: np.ndarray,
    p: np.ndarray,
    weld: np.ndarray,
    workpiece: Workpiece,
    violations: list[Violation],
) -> float:
    """Smallest signed distance of the TCP to the nominal plane outside the weld [m]."""
    sd = workpiece.nominal_distance(p)
    plane_min = float(sd[~weld].min())
    if torch_side_violations(np.array([plane_min]))[0]:
        k = int(np.flatnonzero(~weld)[np.argmin(sd[~weld])])
        violations.append(
            Violation(
                "torch_side",
                -1,
                1.0 + (-plane_min) / TORCH_SIDE_TOL,
                plane_min,
                0.0,
                k,
                float(t[k]),
            )
        )
    return plane_min


def _torques(
    robot: Robot,
    trajectory: Trajectory,
    t: np.ndarray,
    rtol: float,
    violations: list[Violation],
) -> dict[str, np.ndarray]:
    """Peak joint torques against the effort limits (:func:`weldopt.planning.checks.torques.joint_torques`)."""
    idyn = joint_torques(robot, trajectory)
    peak = idyn.peak_sample
    peak_torque = np.abs(idyn.tau[peak, np.arange(robot.nq)])
    peak_time = t[peak]
    peak_torque.setflags(write=False)
    peak_time.setflags(write=False)
    for j in range(robot.nq):
        if not idyn.ratio[j] <= 1.0 + rtol:  # NaN too
            k = int(peak[j])
            violations.append(
                Violation(
                    "torque",
                    j,
                    float(idyn.ratio[j]),
                    float(peak_torque[j]),
                    float(idyn.effort[j]),
                    k,
                    float(t[k]),
                )
            )
    return {
        "torque_ratio": idyn.ratio,
        "peak_torque": peak_torque,
        "peak_torque_time": peak_time,
        "effort": idyn.effort,
    }
