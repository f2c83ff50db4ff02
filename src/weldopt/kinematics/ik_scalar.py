"""The closed form of one pose on Python floats: the single-call path of ``robot.ik``.

:func:`solve_one` is :func:`~weldopt.kinematics.ik_geometry.closed_form_angles` followed by the
joint values and :func:`~weldopt.kinematics.representatives.representatives` of
:func:`~weldopt.kinematics.ik_closed_form.solve_ik_batch`, written for a single pose with the
``math`` module: the same operations in the same order on the same derived OPW parameters
(:func:`~weldopt.kinematics.opw.arm_geometry`), so the same branches, masks and special cases
(``tests/test_ik_scalar.py`` compares the two on thousands of poses). For one pose numpy's
per-call overhead dominates the vectorised code; here there is none.

Written for speed (``bench/bench_kinematics.py``): one pass per arm solution computes its two
wrist branches and their representatives; a joint value that is nearest its target and within
the limits is its own representative (two comparisons), and only the others go through the full
rule (:func:`_rep`, the rule of ``representatives``); the limit mask comes from those. The
per-robot inputs as floats (:func:`scalar_inputs`), the pose checks on floats (:func:`pose_ok`)
and the packers that give read-only arrays over bytes (:data:`PACK_Q`, :data:`PACK_T`) serve
:func:`~weldopt.kinematics.ik_closed_form.solve_ik`.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np

from weldopt.core.rotations import ROTATION_TOL
from weldopt.kinematics.ik_geometry import (
    ELBOW_TOL,
    REACH_TOL,
    SHOULDER_TOL,
    WRIST_TOL,
    ArmGeometry,
    arm_geometry,
)
from weldopt.kinematics.ik_inputs import LIMIT_TOL, KinematicModel

__all__ = ["solve_one", "scalar_inputs", "pose_ok", "FLOAT64", "PACK_Q", "PACK_T"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI
_SHOULDER_OF_ROW = (0, 0, 1, 1)
_ELBOW_SIGN = (1.0, -1.0, -1.0, 1.0)


def _inv(x: float) -> float:
    """``1 / x`` with numpy's semantics at zero (``inf``, signed), no exception."""
    return 1.0 / x if x else math.copysign(math.inf, x)


def _constants(geo: ArmGeometry) -> tuple[Any, ...]:
    """The derived floats of ``geo`` that :func:`solve_one` reads, kept per geometry object.

    (``arm_geometry`` caches those, so a robot's geometry is one object.)
    """
    hit = _CONSTANTS.get(id(geo))
    if hit is not None and hit[0] is geo:
        return hit[1]
    l1 = geo.d3
    l2 = math.hypot(geo.d4, geo.r4)
    scale = l1 + l2
    off, direction = geo.theta_offset.tolist(), geo.direction.tolist()
    mapped = any(off) or any(d < 0.0 for d in direction)
    n = -1.0 if geo.wrist_pi else 1.0
    value = (
        l1,
        l2,
        scale,
        geo.s2,
        geo.r1,
        geo.r6,
        -geo.s2 * geo.b,  # yb
        geo.d2,
        1.0 / (2.0 * l1 * l2),  # k
        (l1 + l2) ** 2,  # outer
        (l1 - l2) ** 2,  # inner
        geo.d4 / l2,  # cos psi
        -geo.s4 * geo.r4 / l2,  # sin psi
        geo.s4,
        geo.s5,
        n,
        geo.wrist_pi,
        tuple(off),
        tuple(direction),
        mapped,
    )
    if len(_CONSTANTS) > 64:
        _CONSTANTS.clear()
    _CONSTANTS[id(geo)] = (geo, value)
    return value


_CONSTANTS: dict[int, tuple[ArmGeometry, tuple[Any, ...]]] = {}


def _rep(x: float, t: float, lo: float, hi: float) -> float:
    """The ``2 pi`` representative of ``x`` [rad] that ``representatives`` chooses, one value.

    Nearest ``t`` (the clipped reference), or, when that one is outside ``[lo, hi]``, the value
    one period towards the range if it is nearer the interval; NaN for a non-finite ``x``.
    """
    k = (x - t) * _INV_TWO_PI
    if -0.5 <= k <= 0.5:  # round(k) is 0 (ties to even, as np.rint)
        o = x
    elif k - k == 0.0:  # finite
        o = x + float(round(k)) * -_TWO_PI
    else:
        return math.nan
    if lo <= o <= hi:
        return o
    sh = o - _TWO_PI if o > hi else o + _TWO_PI
    return sh if max(sh - hi, lo - sh) < max(o - hi, lo - o) else o


def solve_one(
    geo: ArmGeometry,
    T: list[float],
    theta_ref: list[float],
    target: Sequence[float],
    lo: Sequence[float],
    hi: Sequence[float],
) -> tuple[list[float], list[bool], list[bool], tuple[bool, float, bool, bool, bool]]:
    """All 8 branches of one flange pose, as joint values.

    Args:
        geo: The arm's parameters.
        T: The 16 entries of a validated ``T_0_6``, row-major.
        theta_ref: ``(6,)`` reference DH angles [rad] for the free joints.
        target: ``(6,)`` the reference configuration for the representatives clipped to the
            limits [rad] (the clipped zero without one).
        lo: ``(6,)`` lower limits, slack included [rad].
        hi: ``(6,)`` upper limits, slack included [rad].

    Returns:
        ``q`` (the 48 joint values [rad], branch by branch, NaN rows where invalid), ``within``
        (8), ``wrist_singular`` (8, valid rows only) and the pose's ``(reachable, distance [m],
        shoulder_singular, elbow_singular, wrist_at_shoulder)``. Out of reach, ``q`` and the
        masks are empty.
    """
    (
        l1,
        l2,
        scale,
        s2,
        r1,
        r6,
        yb,
        d2,
        k,
        outer,
        inner,
        cpsi,
        spsi,
        s4,
        s5,
        n,
        wrist_pi,
        off,
        direction,
        mapped,
    ) = _constants(geo)
    R00, R01, R02, px, R10, R11, R12, py, R20, R21, R22, pz = T[:12]
    if r6:
        px = px - r6 * R02
        py = py - r6 * R12
        pz = pz - r6 * R22
    pz = pz - r1
    rho2 = px * px + py * py
    # ---- shoulder
    if yb:
        w2 = rho2 - yb * yb
        shoulder_reach = w2 >= -REACH_TOL * scale * scale
        w1 = math.sqrt(max(w2, 0.0))
    else:
        shoulder_reach = True
        w1 = math.sqrt(rho2)
    shoulder = w1 < SHOULDER_TOL * scale
    phi = math.atan2(py, px)
    if yb:
        beta = math.atan2(yb, w1)
        th1 = (phi - beta, phi + _PI + beta)
        inv = 1.0 / (rho2 if rho2 > 0.0 else 1.0)
        c1 = ((px * w1 + py * yb) * inv, -(px * w1 - py * yb) * inv)
        s1 = ((py * w1 - px * yb) * inv, -(py * w1 + px * yb) * inv)
    elif shoulder:  # wrist centre on the base axis: q1 from the reference
        r = theta_ref[0]
        th1 = (r, r + _PI)
        c, s = math.cos(r), math.sin(r)
        c1, s1 = (c, -c), (s, -s)
    else:
        th1 = (phi, phi + _PI)
        inv_rho = 1.0 / w1
        c, s = px * inv_rho, py * inv_rho
        c1, s1 = (c, -c), (s, -s)
    # ---- planar two-link problem per shoulder (one when d2 = 0: the back one mirrors it)
    Y = s2 * pz
    if yb and shoulder:
        X: tuple[float, ...] = (-d2, -d2)
    else:
        X = (w1 - d2, -w1 - d2) if d2 else (w1, -w1)
    mirror = not d2
    planar = []  # per planar problem: |P|^2, reachable, w = sin(gamma) magnitude, cos(gamma), a
    for Xi in X[:1] if mirror else X:
        p2 = Xi * Xi + Y * Y
        omD = (outer - p2) * k
        opD = (p2 - inner) * k
        reach = omD >= -REACH_TOL and opD >= -REACH_TOL and shoulder_reach
        omD = min(max(omD, 0.0), 2.0)
        opD = min(max(opD, 0.0), 2.0)
        wi = math.sqrt(omD * opD)
        cgi = 0.5 * (opD - omD)
        elbow = wi < ELBOW_TOL
        if elbow:
            wi = 0.0
            cgi = -1.0 if cgi < 0.0 else 1.0
        origin = reach and math.sqrt(p2) < SHOULDER_TOL * scale
        planar.append((p2, reach, wi, cgi, (l1 - l2) + l2 * opD, elbow, origin))
    if not (planar[0][1] or (not mirror and planar[1][1])):
        dist = []
        for p2, *_ in planar:
            P = math.sqrt(p2)
            d = max(max(P - (l1 + l2), abs(l1 - l2) - P), 0.0)
            if yb and not shoulder_reach:
                d = abs(yb) - math.sqrt(rho2)
            dist.append(d)
        return [], [], [], (False, min(dist), False, False, False)
    if mirror:
        planar_of_row = (planar[0],) * 4
        elbow_singular = planar[0][5] and planar[0][1]
        any_origin = planar[0][6]
    else:
        planar_of_row = (planar[0], planar[0], planar[1], planar[1])
        elbow_singular = (planar[0][5] and planar[0][1]) or (planar[1][5] and planar[1][1])
        any_origin = planar[0][6] or planar[1][6]
    B10, B12 = s2 * R20, s2 * R22
    ms2 = -s2
    ms5 = -s5
    ms4 = -s4
    mns4 = -n * s4
    k10 = s4 * ms2  # N10 = s4 M20, M20 = -s2 (c1 R10 - s1 R00)
    k12 = n * s4 * ms2  # N12 = n s4 M22
    # ---- representatives: nearest the clipped reference, within the limits
    t0, t1_, t2, t3, t4, t5 = target
    lo0, lo1, lo2, lo3, lo4, lo5 = lo
    hi0, hi1, hi2, hi3, hi4, hi5 = hi
    o0, o1, o2, o3, o4, o5 = off
    e0, e1, e2, e3, e4, e5 = direction
    i2p = _INV_TWO_PI
    q1_of_shoulder = []
    out_q1 = []  # 3 when q1 is out of the limits (both rows of the shoulder), else 0
    for x in th1:
        if mapped:
            x = (x - o0) * e0
        if not (-0.5 <= (x - t0) * i2p <= 0.5 and lo0 <= x <= hi0):
            x = _rep(x, t0, lo0, hi0)
        q1_of_shoulder.append(x)
        out_q1.append(0 if lo0 <= x <= hi0 else 3)
    q: list[float] = []
    within: list[bool] = []
    wrist_singular: list[bool] = []
    for sh, elbow_sign, (_, reach, wj, cg4, a4, _, origin) in zip(
        _SHOULDER_OF_ROW, _ELBOW_SIGN, planar_of_row, strict=True
    ):
        Xs = X[sh]
        sg = (ms2 * elbow_sign) * wj
        b4 = l2 * sg
        cu = a4 * Xs + b4 * Y
        su = a4 * Y - b4 * Xs
        th2 = math.atan2(su, cu)
        h = math.sqrt(cu * cu + su * su)
        if any_origin:
            if h == 0.0:
                h = 1.0
            if origin:
                th2 = theta_ref[1]
                c2, s2a = math.cos(th2), math.sin(th2)
            else:
                c2, s2a = cu / h, su / h
        else:
            inv_h = 1.0 / h if h else _inv(h)
            c2, s2a = cu * inv_h, su * inv_h
        s3 = sg * cpsi - cg4 * spsi
        c3 = cg4 * cpsi + sg * spsi
        th3 = math.atan2(s3, c3)
        c23 = c2 * c3 - s2a * s3
        s23 = s2a * c3 + c2 * s3
        c1r, s1r = c1[sh], s1[sh]
        A00 = c1r * R00 + s1r * R10
        A02 = c1r * R02 + s1r * R12
        # N = rotX(alpha4)^T M (rotX(pi)): M's rows times signs (+-1: exact, folded)
        N00 = c23 * A00 + s23 * B10
        N02 = n * (c23 * A02 + s23 * B12)
        N10 = k10 * (c1r * R10 - s1r * R00)
        N12 = k12 * (c1r * R12 - s1r * R02)
        N20 = ms4 * (-s23 * A00 + c23 * B10)
        N22 = mns4 * (-s23 * A02 + c23 * B12)
        S = math.sqrt(N02 * N02 + N12 * N12)
        wrist = S < WRIST_TOL
        # ---- wrist: theta5 >= 0 (noflip) and the flip
        th5 = math.atan2(S, N22)
        u, v = ms5 * N12, ms5 * N02
        th4 = math.atan2(u, v)
        c5 = N22
        if wrist:
            th4 = theta_ref[3]
            c4, s4w = math.cos(th4), math.sin(th4)
            up = N22 >= 0.0
            th5 = 0.0 if up else _PI
            c5 = 1.0 if up else -1.0
            S = 0.0
        else:
            inv_S = 1.0 / S if S else _inv(S)
            c4 = v * inv_S
            s4w = u * inv_S
        sb = ms5 * S
        Q00 = c5 * (c4 * N00 + s4w * N10) - sb * N20
        Q10 = c4 * N10 - s4w * N00
        th6 = math.atan2(Q10, Q00)
        if wrist_pi:
            th6 = -th6
        if wrist:
            f4, f5, f6 = th4 + 0.0, th5, th6 + 0.0
        else:
            f4, f5, f6 = th4 + _PI, -th5, th6 + _PI
        # ---- joint values q = direction (theta - offset), their representatives and masks
        q1 = q1_of_shoulder[sh]
        if mapped:
            th2, th3 = (th2 - o1) * e1, (th3 - o2) * e2
            th4, th5, th6 = (th4 - o3) * e3, (th5 - o4) * e4, (th6 - o5) * e5
            f4, f5, f6 = (f4 - o3) * e3, (f5 - o4) * e4, (f6 - o5) * e5
        # Each value itself when it is nearest the target and within the limits (the common
        # case), else _rep; out of the limits (a bit of ``out``: 1 the noflip row, 2 the flip
        # row) only where _rep was needed. The flip is often one period above the target.
        out = out_q1[sh]
        k = (th2 - t1_) * i2p
        if -0.5 <= k <= 0.5 and lo1 <= th2 <= hi1:
            q2 = th2
        else:
            q2 = _rep(th2, t1_, lo1, hi1)
            if not lo1 <= q2 <= hi1:
                out |= 3
        k = (th3 - t2) * i2p
        if -0.5 <= k <= 0.5 and lo2 <= th3 <= hi2:
            q3 = th3
        else:
            q3 = _rep(th3, t2, lo2, hi2)
            if not lo2 <= q3 <= hi2:
                out |= 3
        k = (th4 - t3) * i2p
        if -0.5 <= k <= 0.5 and lo3 <= th4 <= hi3:
            a4_ = th4
        else:
            a4_ = _rep(th4, t3, lo3, hi3)
            if not lo3 <= a4_ <= hi3:
                out |= 1
        k = (th5 - t4) * i2p
        if -0.5 <= k <= 0.5 and lo4 <= th5 <= hi4:
            a5 = th5
        else:
            a5 = _rep(th5, t4, lo4, hi4)
            if not lo4 <= a5 <= hi4:
                out |= 1
        k = (th6 - t5) * i2p
        if -0.5 <= k <= 0.5 and lo5 <= th6 <= hi5:
            a6 = th6
        else:
            a6 = _rep(th6, t5, lo5, hi5)
            if not lo5 <= a6 <= hi5:
                out |= 1
        k = (f4 - t3) * i2p
        if -0.5 <= k <= 0.5 and lo3 <= f4 <= hi3:
            b4_ = f4
        elif 0.5 < k < 1.5 and lo3 <= f4 - _TWO_PI <= hi3:
            b4_ = f4 - _TWO_PI
        else:
            b4_ = _rep(f4, t3, lo3, hi3)
            if not lo3 <= b4_ <= hi3:
                out |= 2
        k = (f5 - t4) * i2p
        if -0.5 <= k <= 0.5 and lo4 <= f5 <= hi4:
            b5 = f5
        else:
            b5 = _rep(f5, t4, lo4, hi4)
            if not lo4 <= b5 <= hi4:
                out |= 2
        k = (f6 - t5) * i2p
        if -0.5 <= k <= 0.5 and lo5 <= f6 <= hi5:
            b6 = f6
        elif 0.5 < k < 1.5 and lo5 <= f6 - _TWO_PI <= hi5:
            b6 = f6 - _TWO_PI
        else:
            b6 = _rep(f6, t5, lo5, hi5)
            if not lo5 <= b6 <= hi5:
                out |= 2
        s = q1 + q2 + q3 + a4_ + a5 + a6 + b4_ + b5 + b6
        if reach and s - s == 0.0:  # all finite (NaN and inf propagate to both wrist rows)
            q += (q1, q2, q3, a4_, a5, a6, q1, q2, q3, b4_, b5, b6)
            within += (not out & 1, not out & 2)
            wrist_singular += (wrist, wrist)
        else:  # out of reach on this shoulder, or a non-finite value (NaN or inf)
            q += _NAN_ROWS
            within += (False, False)
            wrist_singular += (False, False)
    return q, within, wrist_singular, (True, 0.0, shoulder, elbow_singular, any_origin)


_NAN_ROWS = (math.nan,) * 12


FLOAT64 = np.dtype(np.float64)
"""The dtype of the poses taken without conversion."""
PACK_T = struct.Struct("16d").pack
"""The 16 entries of a pose as float64 bytes (an array over them is read-only)."""
PACK_Q = struct.Struct("48d").pack
"""The 48 joint values of :func:`solve_one` as float64 bytes (an array over them is read-only)."""
_ScalarInputs = tuple[
    ArmGeometry,
    tuple[float, ...],
    tuple[float, ...],
    tuple[float, ...],
    list[float],
    list[float],
    bool,
]
_SCALAR_INPUTS: dict[int, tuple[object, object, _ScalarInputs]] = {}


def scalar_inputs(robot: KinematicModel) -> _ScalarInputs:
    """What :func:`~weldopt.kinematics.ik_closed_form.solve_ik` reads of the robot, as floats, kept per robot.

    The geometry, the limits with slack [rad], zero clipped to them (the representatives'
    target without ``q_ref``) [rad], the joint offsets [rad] (the reference DH angles without
    ``q_ref``), the directions and whether any is -1. Kept while the robot's ``rows``
    and ``limits`` are the same objects (the cache holds them, so their ids are not reused);
    the geometry is recognised again otherwise.
    """
    rows, lim = robot.rows, robot.limits
    hit = _SCALAR_INPUTS.get(id(robot))
    if hit is not None and hit[0] is rows and hit[1] is lim:
        return hit[2]
    geo = arm_geometry(rows)
    direction = geo.direction.tolist()
    lo = tuple((lim.position_lower - LIMIT_TOL).tolist())
    hi = tuple((lim.position_upper + LIMIT_TOL).tolist())
    value = (
        geo,
        lo,
        hi,
        tuple(min(max(0.0, a), b) for a, b in zip(lo, hi, strict=True)),
        geo.theta_offset.tolist(),
        direction,
        any(d < 0.0 for d in direction),
    )
    if len(_SCALAR_INPUTS) > 64:
        _SCALAR_INPUTS.clear()
    _SCALAR_INPUTS[id(robot)] = (rows, lim, value)
    return value


def pose_ok(v: list[float]) -> bool:
    """The test of :func:`~weldopt.kinematics.ik_inputs.check_poses` for one pose, on floats.

    ``v``: the 16 entries, row-major. False when any test fails (the caller then words the error
    with ``check_poses``). A NaN or an infinite entry fails a comparison below (every one is
    written ``lo <= x <= hi``, false for NaN): the rotation's in the orthonormality tests, the
    position's in ``s - s == 0`` (NaN for a non-finite sum).
    """
    x0, y0, z0, p0, x1, y1, z1, p1, x2, y2, z2, p2, a, b, c, d = v  # columns x, y, z
    s = p0 + p1 + p2
    if not (s - s == 0.0 and abs(a) + abs(b) + abs(c) + abs(d - 1.0) <= 1e-9):
        return False
    tol = ROTATION_TOL
    return (
        -tol <= x0 * x0 + x1 * x1 + x2 * x2 - 1.0 <= tol
        and -tol <= y0 * y0 + y1 * y1 + y2 * y2 - 1.0 <= tol
        and -tol <= z0 * z0 + z1 * z1 + z2 * z2 - 1.0 <= tol
        and -tol <= x0 * y0 + x1 * y1 + x2 * y2 <= tol
        and -tol <= x0 * z0 + x1 * z1 + x2 * z2 <= tol
        and -tol <= y0 * z0 + y1 * z1 + y2 * z2 <= tol
        and -tol
        <= x0 * (y1 * z2 - y2 * z1) + x1 * (y2 * z0 - y0 * z2) + x2 * (y0 * z1 - y1 * z0) - 1.0
        <= tol
    )
