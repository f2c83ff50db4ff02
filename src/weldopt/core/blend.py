"""Blended corners: each corner between two lines replaced by a circular arc tangent to both.

For a corner at waypoint ``c`` turning by ``delta`` between the directions ``u_in`` and
``u_out``, the arc of radius ``r`` touches the incoming line at ``c - d u_in`` and the outgoing
one at ``c + d u_out`` with ``d = r tan(delta / 2)``; it lies within ``r (1 - cos(delta / 2))``
(< r) of the polyline. A line shared by two corners gives each at most half of its length; an
end line may be used up to all but :data:`~weldopt.core.seam.MIN_SEGMENT_LENGTH`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from weldopt.core.seam import MIN_SEGMENT_LENGTH, Arc, Line, Seam
from weldopt.errors import InputError

__all__ = [
    "BlendCorner",
    "OrientationWindow",
    "blend_corners",
    "turn_angle",
    "orientation_windows",
    "frame_tangents",
    "polyline_distance",
    "ORIENTATION_ZONE",
]

ORIENTATION_ZONE = 0.05
"""Default half-width of a blended corner's orientation window [m] of travel on each side."""

_TURN_TOL = 1e-3  # [rad]: joins turning less than this are not corners (as the time law's)


@dataclass(frozen=True)
class BlendCorner:
    """One blended corner.

    Attributes:
        waypoint: Index of the corner's waypoint in the original seam.
        point: ``(3,)`` the corner [m].
        turn: The direction's turn at the corner [rad].
        radius: The arc's radius [m].
        deviation: Largest distance of the arc from the polyline, ``r (1 - cos(turn / 2))`` [m].
        s_mid: Arc length of the arc's midpoint on the blended seam [m].
        u_in: ``(3,)`` unit direction of the line into the corner.
        u_out: ``(3,)`` unit direction of the line out of it.
    """

    waypoint: int
    point: np.ndarray
    turn: float
    radius: float
    deviation: float
    s_mid: float = 0.0
    u_in: np.ndarray | None = None
    u_out: np.ndarray | None = None

    @property
    def arc_length(self) -> float:
        """Length of the corner's arc [m]."""
        return self.radius * self.turn


def turn_angle(u: np.ndarray, w: np.ndarray) -> float:
    """The angle [rad] in ``[0, pi]`` between the directions ``u`` and ``w`` ``(3,)`` (robust near 0)."""
    return math.atan2(float(np.linalg.norm(np.cross(u, w))), float(np.dot(u, w)))


def blend_corners(seam: Seam, radius: float) -> tuple[Seam, tuple[BlendCorner, ...]]:
    """The seam with every line-to-line corner replaced by a tangent arc of ``radius`` [m].

    Raises:
        InputError: ``radius`` is not > 0, a corner involves an arc segment, or the radius does
            not fit at a corner (the corner and the largest radius that fits are named).
    """
    if not (math.isfinite(radius) and radius > 0.0):
        raise InputError(f"blend_radius must be a positive length [m], got {radius!r}")
    segs = seam.segments
    m = len(segs)
    corners: list[tuple[int, float]] = []  # (join index i between segs[i-1] and segs[i], turn)
    for i in range(1, m):
        t_in = segs[i - 1].tangent(np.ones(1))[0]
        t_out = segs[i].tangent(np.zeros(1))[0]
        turn = turn_angle(t_in, t_out)
        if turn <= _TURN_TOL:
            continue
        if not (isinstance(segs[i - 1], Line) and isinstance(segs[i], Line)):
            raise InputError(
                f"corner at waypoint {i}: blended corners join two lines; this one joins an arc"
            )
        if turn > math.pi - 1e-6:
            raise InputError(f"corner at waypoint {i}: the seam turns back on itself; no blend")
        corners.append((i, turn))
    at = {i for i, _ in corners}
    cut: dict[int, float] = {}
    for i, turn in corners:
        share_in = 0.5 if (i - 1) in at else 1.0
        share_out = 0.5 if (i + 1) in at else 1.0
        room = min(
            share_in * segs[i - 1].length - (0 if share_in < 1 else MIN_SEGMENT_LENGTH),
            share_out * segs[i].length - (0 if share_out < 1 else MIN_SEGMENT_LENGTH),
        )
        d = radius * math.tan(turn / 2.0)
        if d > room:
            r_max = room / math.tan(turn / 2.0)
            wp = segs[i].start
            raise InputError(
                f"blend_radius = {radius:g} m does not fit at the corner at waypoint {i} "
                f"{np.round(wp, 6).tolist()} (turn {math.degrees(turn):.4g} deg): the arc would "
                f"start {d * 1e3:.4g} mm before it, the pieces leave {room * 1e3:.4g} mm; the "
                f"largest radius that fits there is {math.floor(r_max * 1e6) / 1e6:g} m"
            )
        cut[i] = d
    out: list[Line | Arc] = []
    start = segs[0].start
    info = []
    for k, seg in enumerate(segs):
        end = seg.end
        if k + 1 in cut:
            u = (seg.end - seg.start) / seg.length
            end = seg.end - cut[k + 1] * u
        if isinstance(seg, Line):
            if float(np.linalg.norm(end - start)) >= MIN_SEGMENT_LENGTH:
                out.append(Line(start, end))
        else:
            out.append(seg)
        if k + 1 in cut:
            c = seg.end
            w = (segs[k + 1].end - segs[k + 1].start) / segs[k + 1].length
            u = (seg.end - seg.start) / seg.length
            a, e = c - cut[k + 1] * u, c + cut[k + 1] * w
            turn = turn_angle(u, w)
            bis = (w - u) / np.linalg.norm(w - u)  # towards the centre
            center = c + bis * radius / math.cos(turn / 2.0)
            mid = center - bis * radius
            s_before = sum(g.length for g in out)
            out.append(Arc(a, mid, e))
            info.append(
                BlendCorner(
                    k + 1,
                    c.copy(),
                    turn,
                    radius,
                    radius * (1.0 - math.cos(turn / 2.0)),
                    s_mid=s_before + 0.5 * radius * turn,
                    u_in=u.copy(),
                    u_out=w.copy(),
                )
            )
            end = e
        start = end
    return Seam(tuple(out)), tuple(info)


def polyline_distance(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """``(K,)``: distance [m] of each of ``points`` ``(K, 3)`` to the polyline ``waypoints``."""
    P = np.asarray(points, dtype=float)
    W = np.asarray(waypoints, dtype=float)
    best = np.full(len(P), np.inf)
    for a, b in zip(W[:-1], W[1:], strict=True):
        ab = b - a
        u = np.clip(((P - a) @ ab) / float(ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(P - (a + u[:, None] * ab), axis=1))
    return best


@dataclass(frozen=True)
class OrientationWindow:
    """Where the torch's frame turns from one leg's direction to the next around a blend.

    Attributes:
        s0: Start of the window [m] (arc length on the blended seam).
        s1: End of the window [m].
        u_in: ``(3,)`` the incoming leg's direction.
        axis: ``(3,)`` unit axis of the turn (``u_in x u_out`` normalised).
        turn: The turn [rad].
    """

    s0: float
    s1: float
    u_in: np.ndarray
    axis: np.ndarray
    turn: float


def orientation_windows(
    length: float, blends: tuple[BlendCorner, ...], zone: float = ORIENTATION_ZONE
) -> tuple[OrientationWindow, ...]:
    """Each blended corner's orientation window, centred on its arc.

    The half-width is ``zone`` [m], shortened so that a window stays on the seam and clear of
    its neighbours' (at most half the distance between two corners' arc midpoints), and never
    shorter than half the corner's own arc (the orientation never turns faster than the arc's
    tangent).

    Args:
        length: The blended seam's length [m].
        blends: The corners (:func:`blend_corners`).
        zone: The wanted half-width [m] (``orientation_zone``).
    """
    out = []
    mids = [c.s_mid for c in blends]
    for k, c in enumerate(blends):
        if c.u_in is None or c.u_out is None:
            continue
        room = min(zone, c.s_mid, length - c.s_mid)
        if k > 0:
            room = min(room, 0.5 * (c.s_mid - mids[k - 1]))
        if k + 1 < len(blends):
            room = min(room, 0.5 * (mids[k + 1] - c.s_mid))
        half = max(room, 0.5 * c.arc_length)
        axis = np.cross(c.u_in, c.u_out)
        axis = axis / np.linalg.norm(axis)
        out.append(OrientationWindow(c.s_mid - half, c.s_mid + half, c.u_in, axis, c.turn))
    return tuple(out)


def smootherstep7(x: np.ndarray) -> np.ndarray:
    """The septic step ``35x^4 - 84x^5 + 70x^6 - 20x^7`` on ``[0, 1]`` (clipped outside).

    0 and 1 at the ends with its first three derivatives 0 there: the turn it drives starts and
    ends with zero rate, acceleration and jerk.
    """
    x = np.clip(x, 0.0, 1.0)
    return x**4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))


def frame_tangents(
    s: np.ndarray, tangent: np.ndarray, windows: tuple[OrientationWindow, ...]
) -> np.ndarray:
    """``(N, 3)`` the directions the torch's seam frame is built from, at progress ``s`` ``(N,)``.

    The seam's tangent outside the windows; inside one, the incoming leg's direction turned
    about the window's axis by ``turn * smootherstep7((s - s0) / (s1 - s0))``, so that the
    torch turns with continuous rate, acceleration and jerk (its position stays on the arc).
    """
    out = np.array(tangent, dtype=float, copy=True)
    for w in windows:
        m = (s >= w.s0) & (s <= w.s1)
        if not m.any():
            continue
        phi = w.turn * smootherstep7((s[m] - w.s0) / (w.s1 - w.s0))
        u, k = w.u_in, w.axis
        c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        out[m] = u * c + np.cross(k, u) * sn + k * float(k @ u) * (1.0 - c)  # Rodrigues
    return out
