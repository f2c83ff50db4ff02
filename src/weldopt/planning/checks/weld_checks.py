"""The weld in a welder's terms, checked from the trajectory's samples alone.

:func:`verify_weld` takes the joint samples of a trajectory, their forward kinematics, and the
seam's geometry (not the planner's samples): each TCP position is projected exactly onto the
seam's centreline (:func:`seam_progress`: lines and arcs), which gives the along-seam progress
``s``, the tangent and the lateral offset. From those it measures the torch's work and travel
angles (:func:`weldopt.core.torch_angles.angles_of`), the progress speed in the steady weld,
the weave's amplitude and frequency (upward zero crossings of the lateral offset), and the TCP's
largest distance from the polyline as written (blended corners).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from weldopt.core.reductions import row_norms
from weldopt.core.seam import Arc, Seam
from weldopt.core.torch_angles import angles_of, seam_frame, work_travel_of
from weldopt.errors import InputError
from weldopt.planning.checks.verification import Violation

if TYPE_CHECKING:
    from weldopt.core.blend import BlendCorner
    from weldopt.core.trajectory import Trajectory
    from weldopt.core.weave import Weave
    from weldopt.kinematics.robot import Robot

__all__ = [
    "ANGLE_TOL_DEG",
    "WEAVE_RTOL",
    "PROGRESS_RTOL",
    "WeldCheck",
    "seam_progress",
    "weld_series",
    "verify_weld",
]

ANGLE_TOL_DEG = 0.05
"""Largest accepted deviation of the work and travel angles from the nominal on the seam [deg]."""
WEAVE_RTOL = 0.03
"""Largest accepted relative error of the weave's measured amplitude and frequency."""
PROGRESS_RTOL = 0.005
"""Largest accepted relative error of the along-seam progress speed in the steady weld."""


def seam_progress(seam: Seam, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact nearest point of the seam's centreline to each of ``P`` ``(K, 3)`` [m].

    Returns:
        ``s`` ``(K,)`` arc length of the nearest point [m], ``tangent`` ``(K, 3)`` unit tangent
        there, ``foot`` ``(K, 3)`` the nearest point [m].
    """
    P = np.atleast_2d(np.asarray(P, dtype=float))
    best = np.full(len(P), np.inf)
    s_out = np.zeros(len(P))
    t_out = np.zeros((len(P), 3))
    f_out = np.zeros((len(P), 3))
    s0 = 0.0
    for seg in seam.segments:
        if isinstance(seg, Arc):
            e1 = (seg.start - seg.center) / seg.radius
            e2 = np.cross(seg.axis, e1)
            d = P - seg.center
            th = np.mod(np.arctan2(d @ e2, d @ e1), 2.0 * math.pi)
            # outside the swept angle: the nearer end
            out = th > seg.angle
            th = np.where(out & (th - seg.angle > 2.0 * math.pi - th), 0.0, th)
            th = np.clip(th, 0.0, seg.angle)
            u = th / seg.angle
        else:
            ab = seg.end - seg.start
            u = np.clip(((P - seg.start) @ ab) / float(ab @ ab), 0.0, 1.0)
        foot = seg.point(u)
        dist = row_norms(P - foot)
        better = dist < best
        if better.all():  # the first segment, or a nearer one everywhere: no masks
            best, s_out, t_out, f_out = dist, s0 + u * seg.length, seg.tangent(u), foot
        else:
            best[better] = dist[better]
            s_out[better] = s0 + u[better] * seg.length
            t_out[better] = seg.tangent(u)[better]
            f_out[better] = foot[better]
        s0 += seg.length
    return s_out, t_out, f_out


def periodic_crossings(y: np.ndarray, t: np.ndarray, level: float) -> np.ndarray:
    """Times [s] where ``y`` rises through ``+level`` after having been below ``-level``.

    A crossing detector with hysteresis: once per period of a weave whatever its dwells (a
    dwell at the centre, where the offset hovers about 0 by round-off, counts no crossing);
    the time is interpolated linearly between the two samples around the crossing.
    """
    if not level > 0.0 or len(y) < 2:
        return np.zeros(0)
    out = []
    armed = bool(y[0] < -level)
    for k in np.flatnonzero((y[:-1] < level) & (y[1:] >= level) | (y[1:] < -level)):
        if y[k + 1] < -level:
            armed = True
        elif armed:
            out.append(t[k] + (level - y[k]) * (t[k + 1] - t[k]) / (y[k + 1] - y[k]))
            armed = False
    return np.asarray(out)


def weld_series(
    robot: Robot, trajectory: Trajectory, seam: Seam, normal: np.ndarray, frame: str = "tcp"
) -> dict[str, np.ndarray]:
    """The measured series over the arc-on samples, for the plots.

    Returns:
        ``{"t" [s], "s" [m] progress, "work_deg", "travel_deg", "lateral" [m] offset along b}``.
    """
    idx = np.flatnonzero(np.asarray(trajectory.arc_on, dtype=bool))
    T = robot.fk(np.asarray(trajectory.q)[idx], frame)
    s, tang, foot = seam_progress(seam, T[:, :3, 3])
    ang = np.degrees(angles_of(T[:, :3, :3], tang, normal))
    _, b, _ = seam_frame(tang, normal)
    lat = np.einsum("ij,ij->i", T[:, :3, 3] - foot, b)
    return {
        "t": np.asarray(trajectory.t)[idx],
        "s": s,
        "work_deg": ang[:, 0],
        "travel_deg": ang[:, 1],
        "lateral": lat,
    }


@dataclass(frozen=True)
class WeldCheck:
    """The welder's figures of a trajectory, measured from its samples.

    Attributes:
        work_angle_deg: ``{"min", "max", "nominal", "worst_deviation"}`` over the arc-on samples [deg].
        travel_angle_deg: Likewise for the travel angle [deg].
        angle_tol_deg: The accepted deviation (the nominal's window plus :data:`ANGLE_TOL_DEG`).
        progress_speed_error: Largest relative error of the progress speed ``ds/dt`` in the
            steady weld, or ``None`` when there is no steady window.
        weave: ``{"amplitude_m", "frequency_hz", "amplitude_error", "frequency_error", "periods"}``
            measured, or ``None`` without a weave.
        blend_deviation_m: Largest TCP distance from the polyline as written, over the arc-on
            samples [m], or ``None`` without blended corners.
        blend_radius_m: The blends' radius [m], or ``None``.
        violations: What is outside its tolerance.
        window_angles_deg: ``{"work": [min, max], "travel": [min, max]}`` realised in the
            blends' orientation windows [deg] (they change there by design: the torch turns
            from one leg's frame to the next), or ``None`` without windows. The nominal check
            (``work_angle_deg``, ``travel_angle_deg``) covers the samples outside them.
    """

    work_angle_deg: dict[str, float] | None
    travel_angle_deg: dict[str, float] | None
    angle_tol_deg: float
    progress_speed_error: float | None
    weave: dict[str, float] | None
    blend_deviation_m: float | None
    blend_radius_m: float | None
    violations: tuple[Violation, ...]
    window_angles_deg: dict[str, list[float]] | None = None

    @property
    def ok(self) -> bool:
        """True when nothing is violated."""
        return not self.violations

    def raise_for_violations(self) -> None:
        """Raise :class:`~weldopt.errors.LimitViolation` for the first violation, if any."""
        from weldopt.errors import LimitViolation

        if self.violations:
            v = self.violations[0]
            raise LimitViolation(
                f"trajectory fails its weld verification: {v}",
                quantity=v.quantity,
                joint=v.joint,
                ratio=v.ratio,
            )

    def as_dict(self) -> dict[str, Any]:
        """The ``weld`` part of ``report.json``."""
        from weldopt._io import report_dict

        return report_dict(self, keys={"progress_speed_error": "progress_speed_error_rel"})


def _stats(x: np.ndarray, nominal: float | None) -> dict[str, float]:
    out = {"min": float(x.min()), "max": float(x.max())}
    if nominal is not None:
        out["nominal"] = nominal
        out["worst_deviation"] = float(np.max(np.abs(x - nominal)))
    return out


def _violation(
    quantity: str, ratio: float, value: float, limit: float, k: int, t: float
) -> Violation:
    return Violation(quantity, -1, ratio, value, limit, k, t)


def verify_weld(
    robot: Robot,
    trajectory: Trajectory,
    seam: Seam,
    normal: np.ndarray,
    *,
    speed: float,
    nominal_deg: tuple[float, float] | None = None,
    window_deg: tuple[float, float] = (0.0, 0.0),
    weave: Weave | None = None,
    polyline: np.ndarray | None = None,
    blends: Sequence[BlendCorner] = (),
    steady: Sequence[tuple[float, float]] = (),
    frame: str = "tcp",
    tcp: np.ndarray | None = None,
    windows: Sequence[tuple[float, float]] = (),
) -> WeldCheck:
    """Measure the angles, progress speed, weave and blend deviation of a trajectory.

    Args:
        robot: The robot (FK).
        trajectory: The trajectory (its ``q``, ``t`` and ``arc_on`` only).
        seam: The seam's centreline (blended, without the weave).
        normal: ``(3,)`` the plate normal.
        speed: The travel speed [m/s] the progress speed is compared with.
        nominal_deg: The nominal ``(work, travel)`` angles [deg], or ``None`` (only measured).
        window_deg: Their windows' half-widths [deg] (``tool_axis`` mode).
        weave: The weave whose amplitude and frequency are measured, if any.
        polyline: ``(M, 3)`` the waypoints as written, for the blend deviation.
        blends: The blended corners (their radius bounds the deviation).
        steady: ``(t0, t1)`` windows [s] of the constant-speed weld.
        frame: The robot frame on the seam.
        windows: ``(s0, s1)`` [m] ranges of the measured progress where the torch turns on
            purpose (blends' orientation windows): left out of the nominal angle check, their
            realised angles reported on their own.
        tcp: ``(K, 4, 4)`` the poses of ``trajectory.q`` (``frame``'s, by either FK) of every
            sample when the caller has them already (:attr:`weldopt.planning.seam.timeline.TimedPlan.tcp`);
            default: computed for the arc-on samples.
    """
    from weldopt.core.blend import polyline_distance

    t = np.asarray(trajectory.t)
    on = np.asarray(trajectory.arc_on, dtype=bool)
    viol: list[Violation] = []
    idx = np.flatnonzero(on)
    if tcp is not None and np.shape(tcp) != (len(t), 4, 4):
        raise InputError(
            f"tcp must be ({len(t)}, 4, 4), the poses of the samples; got {np.shape(tcp)}"
        )
    if tcp is None:
        T = robot.fk(np.asarray(trajectory.q)[idx], frame)
    elif len(idx) and idx[-1] - idx[0] + 1 == len(idx):  # one run of samples: no copy
        T = np.asarray(tcp)[idx[0] : idx[-1] + 1]
    else:
        T = np.asarray(tcp)[idx]
    P = T[:, :3, 3]
    s, tang, foot = seam_progress(seam, P)
    ang_all = np.degrees(work_travel_of(T[:, :3, :3], tang, normal))  # (N, 2) work, travel
    inside = np.zeros(len(s), dtype=bool)
    for a, b in windows:
        inside |= (s >= a) & (s <= b)
    window_angles = None
    if inside.any():
        window_angles = {
            "work": [float(ang_all[inside, 0].min()), float(ang_all[inside, 0].max())],
            "travel": [float(ang_all[inside, 1].min()), float(ang_all[inside, 1].max())],
        }
    keep = np.flatnonzero(~inside)
    ang = ang_all[keep] if len(keep) else ang_all
    tol = ANGLE_TOL_DEG + max(window_deg)
    work = _stats(ang[:, 0], None if nominal_deg is None else nominal_deg[0])
    travel = _stats(ang[:, 1], None if nominal_deg is None else nominal_deg[1])
    if nominal_deg is not None and len(keep):
        for j, name in enumerate(("work_angle", "travel_angle")):
            dev = np.abs(ang[:, j] - nominal_deg[j])
            lim = ANGLE_TOL_DEG + window_deg[j]
            k = int(np.argmax(dev))
            if dev[k] > lim:
                viol.append(
                    _violation(
                        name,
                        dev[k] / lim,
                        float(ang[k, j]),
                        lim,
                        int(idx[keep[k]]),
                        float(t[idx[keep[k]]]),
                    )
                )
    # progress speed over the steady windows (central differences of the measured progress)
    err = None
    dt = trajectory.dt
    m = np.zeros(len(idx), dtype=bool)
    for a, b in steady:
        m |= (t[idx] >= a + 2 * dt) & (t[idx] <= b - 2 * dt)
    inner = np.flatnonzero(m[1:-1]) + 1
    inner = inner[(idx[inner + 1] - idx[inner - 1]) == 2]  # consecutive samples only
    if len(inner):
        v = (s[inner + 1] - s[inner - 1]) / (t[idx[inner + 1]] - t[idx[inner - 1]])
        rel = np.abs(v - speed) / speed
        k = int(np.argmax(rel))
        err = float(rel[k])
        if err > PROGRESS_RTOL:
            kk = int(idx[inner[k]])
            viol.append(
                _violation(
                    "progress_speed", err / PROGRESS_RTOL, float(v[k]), speed, kk, float(t[kk])
                )
            )
    wv = None
    if weave is not None and len(inner):
        _, b_axis, _ = seam_frame(tang, normal)
        lat = np.einsum("ij,ij->i", P - foot, b_axis)
        sel = inner
        y, ts = lat[sel], t[idx[sel]]
        amp = 0.5 * float(y.max() - y.min())
        crossings = periodic_crossings(y, ts, 0.5 * amp)
        freq = (
            (len(crossings) - 1) / float(crossings[-1] - crossings[0])
            if len(crossings) > 1
            else 0.0
        )
        a_err = abs(amp - weave.amplitude) / weave.amplitude
        f_err = abs(freq - weave.frequency) / weave.frequency
        wv = {
            "amplitude_m": amp,
            "frequency_hz": freq,
            "amplitude_error": a_err,
            "frequency_error": f_err,
            "periods": float(max(len(crossings) - 1, 0)),
        }
        k0 = int(idx[sel[0]])
        for name, e in (("weave_amplitude", a_err), ("weave_frequency", f_err)):
            if e > WEAVE_RTOL:
                value = amp if name == "weave_amplitude" else freq
                limit = weave.amplitude if name == "weave_amplitude" else weave.frequency
                viol.append(_violation(name, e / WEAVE_RTOL, value, limit, k0, float(t[k0])))
    dev = radius = None
    if blends and polyline is not None:
        d = polyline_distance(P, polyline)
        k = int(np.argmax(d))
        dev, radius = float(d[k]), float(max(c.radius for c in blends))
        if dev > radius:
            viol.append(
                _violation(
                    "blend_deviation", dev / radius, dev, radius, int(idx[k]), float(t[idx[k]])
                )
            )
    return WeldCheck(
        work_angle_deg=work,
        travel_angle_deg=travel,
        angle_tol_deg=tol,
        progress_speed_error=err,
        weave=wv,
        blend_deviation_m=dev,
        blend_radius_m=radius,
        violations=tuple(viol),
        window_angles_deg=window_angles,
    )
