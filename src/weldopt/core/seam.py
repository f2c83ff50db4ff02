"""Seam geometry (lines and circular arcs) and its discretisation by arc length.

A seam is a chain of segments from its first waypoint: straight lines, and circular arcs
through a via point. :func:`discretize` samples each segment evenly, never farther apart than
the step, keeping every waypoint exactly; the torch orientation is held constant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from weldopt.ceilings import MAX_SAMPLES_PER_SEAM, MAX_WAYPOINTS_PER_SEAM, count_text, round_up
from weldopt.errors import InputError

__all__ = [
    "Line",
    "Arc",
    "Seam",
    "SeamSamples",
    "discretize",
    "sample_count",
    "smallest_step",
    "MIN_SEGMENT_LENGTH",
    "TURN_LENGTH",
]

MIN_SEGMENT_LENGTH = 1e-6
"""Segments shorter than this [m] are rejected (repeated waypoints)."""


def _vec3(x: object, name: str) -> np.ndarray:
    a = np.array(x, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be 3 finite coordinates [m], got {x!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Line:
    """A straight segment from ``start`` to ``end`` (both ``(3,)`` [m], frame 0)."""

    start: np.ndarray
    end: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vec3(self.start, "line start"))
        object.__setattr__(self, "end", _vec3(self.end, "line end"))
        if self.length < MIN_SEGMENT_LENGTH:
            raise InputError(
                f"line from {self.start.tolist()} to {self.end.tolist()} has zero length"
            )

    @property
    def length(self) -> float:
        """Length [m]."""
        return float(np.linalg.norm(self.end - self.start))

    def point(self, u: np.ndarray) -> np.ndarray:
        """Points at fractions ``u`` ``(K,)`` of the length, ``(K, 3)``."""
        u = np.asarray(u, dtype=float)[:, None]
        return (1.0 - u) * self.start + u * self.end

    def tangent(self, u: np.ndarray) -> np.ndarray:
        """Unit tangents at fractions ``u``, ``(K, 3)``."""
        d = (self.end - self.start) / self.length
        return np.broadcast_to(d, (np.size(u), 3)).copy()


@dataclass(frozen=True)
class Arc:
    """A circular arc from ``start`` through ``via`` to ``end`` (each ``(3,)`` [m], frame 0).

    Attributes (derived): ``center`` ``(3,)``, ``radius`` [m], ``axis`` ``(3,)`` unit normal of the
    arc's plane oriented so that the arc turns positively about it, ``angle`` swept [rad] in
    ``(0, 2 pi)``.
    """

    start: np.ndarray
    via: np.ndarray
    end: np.ndarray
    # derived in __post_init__: not constructor arguments, not in repr or equality
    center: np.ndarray = field(init=False, repr=False, compare=False)
    radius: float = field(init=False, repr=False, compare=False)
    axis: np.ndarray = field(init=False, repr=False, compare=False)
    angle: float = field(init=False, repr=False, compare=False)
    _e1: np.ndarray = field(init=False, repr=False, compare=False)
    _e2: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = _vec3(self.start, "arc start")
        b = _vec3(self.via, "arc via")
        c = _vec3(self.end, "arc end")
        object.__setattr__(self, "start", a)
        object.__setattr__(self, "via", b)
        object.__setattr__(self, "end", c)
        ab, ac = b - a, c - a
        n = np.cross(ab, ac)
        nn = float(np.linalg.norm(n))
        scale = max(float(np.linalg.norm(ab)), float(np.linalg.norm(ac)), MIN_SEGMENT_LENGTH)
        if (
            nn < 1e-9 * scale**2
            or min(np.linalg.norm(ab), np.linalg.norm(c - b)) < MIN_SEGMENT_LENGTH
        ):
            raise InputError(
                f"arc {a.tolist()} -> via {b.tolist()} -> {c.tolist()}: the three points are "
                "collinear or repeated, no circle passes through them"
            )
        axis = n / nn
        # circumcentre of the triangle (a, b, c)
        center = a + (np.dot(ac, ac) * np.cross(n, ab) + np.dot(ab, ab) * np.cross(ac, n)) / (
            2.0 * nn**2
        )
        radius = float(np.linalg.norm(a - center))
        e1 = (a - center) / radius
        e2 = np.cross(axis, e1)
        vc = c - center
        angle = math.atan2(float(vc @ e2), float(vc @ e1)) % (2.0 * math.pi)
        for name, val in (("center", center), ("axis", axis), ("_e1", e1), ("_e2", e2)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "angle", angle)

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return self.radius * self.angle

    def point(self, u: np.ndarray) -> np.ndarray:
        """Points at fractions ``u`` ``(K,)`` of the arc length, ``(K, 3)``; exact at the ends."""
        u = np.asarray(u, dtype=float)
        th = u * self.angle
        p = self.center + self.radius * (
            np.cos(th)[:, None] * self._e1 + np.sin(th)[:, None] * self._e2
        )
        p[u == 0.0] = self.start
        p[u == 1.0] = self.end
        return p

    def tangent(self, u: np.ndarray) -> np.ndarray:
        """Unit tangents at fractions ``u``, ``(K, 3)``."""
        th = np.asarray(u, dtype=float) * self.angle
        return -np.sin(th)[:, None] * self._e1 + np.cos(th)[:, None] * self._e2


Segment = Line | Arc


@dataclass(frozen=True)
class Seam:
    """A chain of segments; each starts where the previous one ends.

    Attributes:
        segments: The lines and arcs, in order.
    """

    segments: tuple[Segment, ...]

    def __post_init__(self) -> None:
        if not self.segments:
            raise InputError("a seam needs at least one segment (two waypoints)")
        if len(self.segments) + 1 > MAX_WAYPOINTS_PER_SEAM:
            raise InputError(
                f"a seam of {len(self.segments) + 1:,} waypoints is over the ceiling of "
                f"{MAX_WAYPOINTS_PER_SEAM:,} (MAX_WAYPOINTS_PER_SEAM)"
            )
        for i in range(1, len(self.segments)):
            gap = np.linalg.norm(self.segments[i].start - self.segments[i - 1].end)
            if gap > 1e-12:
                raise InputError(
                    f"segment {i} does not start where segment {i - 1} ends (gap {gap:.3e} m)"
                )

    @classmethod
    def polyline(cls, points: Sequence[Sequence[float]] | np.ndarray) -> Seam:
        """A seam of straight lines through ``points`` ``(M, 3)`` [m], ``M >= 2``."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
            raise InputError(f"a polyline needs (M >= 2, 3) points, got shape {pts.shape}")
        return cls(tuple(Line(pts[i], pts[i + 1]) for i in range(len(pts) - 1)))

    @property
    def waypoints(self) -> np.ndarray:
        """``(M, 3)``: the first start and every segment's end [m] (via points excluded)."""
        return np.array([self.segments[0].start] + [s.end for s in self.segments])

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(sum(s.length for s in self.segments))


@dataclass(frozen=True)
class SeamSamples:
    """The discretised seam.

    Attributes:
        s: ``(N,)`` arc length from the seam start [m], increasing.
        p: ``(N, 3)`` target positions of the TCP in frame 0 [m].
        R: ``(N, 3, 3)`` target orientations ``R_0_tcp``.
        tangent: ``(N, 3)`` unit tangent of the seam (at a corner, that of the segment ending there).
        segment: ``(N,)`` index of the segment each sample belongs to (a shared end point belongs
            to the segment it ends).
        waypoint_sample: ``(M,)`` sample index of each waypoint.
        turns: ``(i0, i1)`` inclusive sample ranges where the TCP rests at a stopped corner while
            the torch turns from one leg's frame to the next (torch angles); ``s`` goes on there
            as a virtual progress (:data:`TURN_LENGTH` per radian), so that the joint path and
            its time law treat the turn as a piece of its own.
    """

    s: np.ndarray
    p: np.ndarray
    R: np.ndarray
    tangent: np.ndarray
    segment: np.ndarray
    waypoint_sample: np.ndarray
    turns: tuple[tuple[int, int], ...] = ()

    def __len__(self) -> int:
        return int(self.s.shape[0])

    def nearest_waypoint(self, sample: int) -> int:
        """Index of the waypoint closest in arc length to ``sample``."""
        return int(np.argmin(np.abs(self.s[self.waypoint_sample] - self.s[sample])))


TURN_LENGTH = 0.02
"""Virtual progress [m] per radian of a torch turning at rest at a stopped corner: at the travel
speed the torch turns at ``speed / TURN_LENGTH`` [rad/s] (20 mm per radian: 8 mm/s turns 23 deg/s)."""


def sample_count(seam: Seam, step: float) -> float:
    """Number of samples :func:`discretize` makes of ``seam`` at ``step`` [m], without making them.

    Returns:
        ``1 + sum(ceil(L_i / step))`` over the segments, as a float (``inf`` when it overflows),
        so that an absurd step can be compared with :data:`~weldopt.ceilings.MAX_SAMPLES_PER_SEAM`.
    """
    total = 1.0
    for seg in seam.segments:
        ratio = seg.length / step
        if not ratio < 1e15:  # also NaN and inf: beyond any ceiling
            return math.inf
        total += max(1, math.ceil(ratio - 1e-9))
    return total


def smallest_step(seam: Seam, max_samples: int = MAX_SAMPLES_PER_SEAM) -> float:
    """A step [m] (rounded up to two digits) at which ``seam`` has at most ``max_samples`` samples."""
    spare = max_samples - 1 - len(seam.segments)  # ceil() adds at most one per segment
    if spare <= 0:
        return math.inf
    step = round_up(seam.length / spare)
    while sample_count(seam, step) > max_samples:  # pragma: no cover - the bound is sufficient
        step = round_up(step * 1.01)
    return step


def discretize(
    seam: Seam, R_0_tcp: np.ndarray, step: float, *, max_turn: float | None = None
) -> SeamSamples:
    """Sample the seam by arc length with a constant torch orientation.

    Each segment of length ``L`` gets ``ceil(L / step)`` equal intervals, so samples are evenly
    spaced within a segment, never farther apart than ``step``, and every waypoint is a sample.

    Args:
        seam: The seam.
        R_0_tcp: ``(3, 3)`` torch orientation held along the seam.
        step: Largest distance between samples [m], > 0.
        max_turn: When given, an arc also gets at least ``ceil(angle / max_turn)`` intervals
            (largest turn between samples [rad]; blended corners use it, so that the joint spline
            follows the small arc closely).

    Returns:
        The samples.

    Raises:
        InputError: ``step`` is not a finite length > 0, or it asks for more than
            :data:`~weldopt.ceilings.MAX_SAMPLES_PER_SEAM` samples (checked before sampling).
    """
    if not (math.isfinite(step) and step > 0.0):
        raise InputError(f"step must be a positive finite length [m], got {step!r}")
    n = sample_count(seam, step)
    if n > MAX_SAMPLES_PER_SEAM:
        raise InputError(
            f"a step of {step:g} m on the {seam.length:.6g} m seam asks for {count_text(n)} samples, "
            f"more than the ceiling of {MAX_SAMPLES_PER_SEAM:,} (MAX_SAMPLES_PER_SEAM); "
            f"use a step of at least {smallest_step(seam):.2g} m"
        )
    ps, ts, ss, segs, wps = (
        [seam.segments[0].start[None, :]],
        [seam.segments[0].tangent(np.zeros(1))],
        [np.zeros(1)],
        [np.zeros(1, dtype=int)],
        [0],
    )
    s0 = 0.0
    count = 1
    for i, seg in enumerate(seam.segments):
        n = max(1, math.ceil(seg.length / step - 1e-9))
        if max_turn is not None and isinstance(seg, Arc):
            n = max(n, math.ceil(seg.angle / max_turn - 1e-9))
        u = np.arange(1, n + 1) / n
        ps.append(seg.point(u))
        ts.append(seg.tangent(u))
        ss.append(s0 + u * seg.length)
        segs.append(np.full(n, i))
        s0 += seg.length
        count += n
        wps.append(count - 1)
    p = np.concatenate(ps)
    R = np.broadcast_to(np.asarray(R_0_tcp, dtype=float), (p.shape[0], 3, 3)).copy()
    out = SeamSamples(
        s=np.concatenate(ss),
        p=p,
        R=R,
        tangent=np.concatenate(ts),
        segment=np.concatenate(segs),
        waypoint_sample=np.array(wps),
    )
    for a in (out.s, out.p, out.R, out.tangent, out.segment, out.waypoint_sample):
        a.setflags(write=False)
    return out
