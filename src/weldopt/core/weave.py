"""Weaving: a lateral pattern across the seam, in the plate, whose phase follows the progress.

The weave is geometric: its phase is ``s / wavelength`` with ``s`` the along-seam progress
[m] and ``wavelength = speed / frequency`` [m], so a speed ramp at the seam's ends keeps the
pattern in place. The TCP moves by ``offset(s) b`` with ``b = n x t`` (the seam frame's lateral
axis, :func:`weldopt.core.torch_angles.seam_frame`: positive = left of the travel direction,
seen from the torch); the torch orientation stays that of the seam.

Patterns of one period (phase ``u`` in ``[0, 1)``, amplitude ``A``):

- ``sine``: ``A sin(2 pi u)``;
- ``zigzag``: the triangle wave through ``0, +A, 0, -A, 0`` (linear between);
- ``trapezoid``: the zigzag with holds: ``dwell_left`` at ``+A``, ``dwell_right`` at ``-A``,
  ``dwell_center`` at 0 at the end of the period (times [s], at the travel speed).

The zigzag's and trapezoid's turns are rounded, as controllers round them: at each turn the
slope changes over ``rounding`` of the period (less where the next turn is nearer) with a
constant-magnitude lateral jerk, so the lateral velocity and acceleration stay continuous and
the jerk bounded (the least peak jerk a turn of that width can have); the profile is then
scaled so that its extremes are exactly ``+-A`` (the amplitude is kept). ``rounding = 0`` gives
the sharp pattern (an infinite acceleration at each turn). :meth:`Weave.rounding_deviation`
states how far the rounded pattern is from the sharp one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from weldopt.core.seam import SeamSamples
from weldopt.core.torch_angles import seam_frame
from weldopt.errors import Infeasible, InputError

__all__ = ["Weave", "WEAVE_PATTERNS", "MIN_SAMPLES_PER_PERIOD", "weave_samples", "weave_infeasible"]

WEAVE_PATTERNS = ("sine", "zigzag", "trapezoid")
MIN_SAMPLES_PER_PERIOD = 20
"""The seam step must give at least this many samples per weave period."""
ROUNDING = 0.3
"""Default share of the period over which a zigzag's or trapezoid's turn is rounded."""


@dataclass(frozen=True)
class Weave:
    """The ``[seam.weave]`` table.

    Attributes:
        pattern: One of :data:`WEAVE_PATTERNS`.
        amplitude: Half-width across the seam [m], > 0.
        frequency: [Hz], > 0.
        dwell_left: ``trapezoid``: hold at ``+amplitude`` (left) [s].
        dwell_right: ``trapezoid``: hold at ``-amplitude`` (right) [s].
        dwell_center: ``trapezoid``: hold at the centre, once per period [s].
        rounding: ``zigzag``/``trapezoid``: the share of the period over which each turn is
            rounded, in ``[0, 0.5]`` (0: sharp turns; at most the time to the next turn).
    """

    pattern: str = "sine"
    amplitude: float = 0.002
    frequency: float = 1.0
    dwell_left: float = 0.0
    dwell_right: float = 0.0
    dwell_center: float = 0.0
    rounding: float = ROUNDING

    def __post_init__(self) -> None:
        if self.pattern not in WEAVE_PATTERNS:
            raise InputError(f"weave pattern must be one of {WEAVE_PATTERNS}, got {self.pattern!r}")
        for name in ("amplitude", "frequency"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise InputError(f"weave {name} must be > 0, got {v!r}")
        dwells = self.dwell_left + self.dwell_right + self.dwell_center
        if self.pattern != "trapezoid" and dwells > 0.0:
            raise InputError("weave dwells need pattern = 'trapezoid'")
        if not (math.isfinite(self.rounding) and 0.0 <= self.rounding <= 0.5):
            raise InputError(f"weave rounding must be in [0, 0.5] of the period, got {self.rounding!r}")
        if dwells >= self.period:
            raise InputError(
                f"the weave dwells ({dwells:g} s) leave no time to move in the "
                f"{self.period:g} s period (1 / frequency)"
            )

    @property
    def period(self) -> float:
        """[s]."""
        return 1.0 / self.frequency

    def wavelength(self, speed: float) -> float:
        """Progress per period [m] at the travel speed ``speed`` [m/s]."""
        return speed / self.frequency

    def max_step(self, speed: float) -> float:
        """The largest seam step [m] with :data:`MIN_SAMPLES_PER_PERIOD` samples per period."""
        return self.wavelength(speed) / MIN_SAMPLES_PER_PERIOD

    def offset(self, s: np.ndarray, speed: float) -> np.ndarray:
        """Lateral offset [m] at progress ``s`` ``(N,)`` [m]."""
        u = np.mod(np.asarray(s, dtype=float) / self.wavelength(speed), 1.0)
        A = self.amplitude
        if self.pattern == "sine":
            return A * np.sin(2.0 * math.pi * u)
        xs, ys = self._breakpoints()
        y = np.interp(u, xs, ys)
        if self.rounding == 0.0:
            return y
        return (y + self._rounding_correction(u, xs, ys)) * self._scale()

    def _breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """One period's corners ``(phase, offset)``: 0 -> +A, hold, +A -> -A, hold, -A -> 0, hold."""
        T = self.period
        A = self.amplitude
        dl, dr, dc = (self.dwell_left / T, self.dwell_right / T, self.dwell_center / T)
        r = (1.0 - dl - dr - dc) / 4.0  # one quarter ramp (0 -> A) as a fraction of the period
        xs = np.cumsum([0.0, r, dl, 2 * r, dr, r, dc])
        ys = np.array([0.0, A, A, -A, -A, 0.0, 0.0])
        keep = np.r_[True, np.diff(xs) > 0.0]  # holds of no time are no pieces
        return xs[keep], ys[keep]

    def _rounding_correction(self, u: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """What the rounded turns add to the sharp pattern at phases ``u`` (periodic).

        At a turn of slope ``dm`` at phase ``x_k`` the slope changes over ``[x_k - b/2, x_k +
        b/2]`` with a constant-magnitude lateral jerk (a triangle of acceleration, the least
        peak jerk for the turn): the added offset is ``dm b (2/3) min(t, 1 - t)^3`` with
        ``t = (u - x_k + b/2) / b``, zero outside the window. ``b`` is ``rounding``, at most the
        distance to the neighbouring turns.
        """
        slopes = np.diff(ys) / np.diff(xs)
        n = len(slopes)
        dms = np.array([slopes[k] - slopes[k - 1] for k in range(n)])
        corners = [k for k in range(n) if abs(dms[k]) > 1e-12 * self.amplitude]
        out = np.zeros_like(u)
        for i, k in enumerate(corners):
            prev_x = xs[corners[i - 1]] - (1.0 if i == 0 else 0.0)
            next_x = xs[corners[(i + 1) % len(corners)]] + (1.0 if i + 1 == len(corners) else 0.0)
            if len(corners) == 1:
                prev_x, next_x = xs[k] - 1.0, xs[k] + 1.0
            b = min(self.rounding, xs[k] - prev_x, next_x - xs[k])
            for shift in (-1.0, 0.0, 1.0):
                t = (u - (xs[k] + shift) + 0.5 * b) / b
                m = (t > 0.0) & (t < 1.0)
                out[m] += dms[k] * b * (2.0 / 3.0) * np.minimum(t[m], 1.0 - t[m]) ** 3
        return out

    def _scale(self) -> float:
        """The factor that brings the rounded pattern's extremes back to ``+-amplitude``."""
        grid = np.linspace(0.0, 1.0, 4097)
        xs, ys = self._breakpoints()
        y = np.interp(grid, xs, ys) + self._rounding_correction(grid, xs, ys)
        return self.amplitude / float(np.max(np.abs(y)))

    def rounding_deviation(self) -> float:
        """Largest distance [m] of the rounded pattern from the sharp one, over a period."""
        if self.pattern == "sine" or self.rounding == 0.0:
            return 0.0
        grid = np.linspace(0.0, 1.0, 4097)
        xs, ys = self._breakpoints()
        sharp = np.interp(grid, xs, ys)
        rounded = (sharp + self._rounding_correction(grid, xs, ys)) * self._scale()
        return float(np.max(np.abs(rounded - sharp)))


def weave_samples(
    samples: SeamSamples, weave: Weave, speed: float, normal: np.ndarray
) -> SeamSamples:
    """The samples moved by the weave's lateral offset along ``b``; ``s`` stays the progress.

    Raises:
        InputError: The samples are farther apart than :meth:`Weave.max_step`.
    """
    ds = float(np.max(np.diff(samples.s))) if len(samples) > 1 else 0.0
    if ds > weave.max_step(speed) * (1.0 + 1e-9):
        raise InputError(
            f"the seam step ({ds * 1e3:.4g} mm between samples) is too coarse for the weave: "
            f"a {weave.wavelength(speed) * 1e3:.4g} mm wavelength (speed / frequency) needs at "
            f"least {MIN_SAMPLES_PER_PERIOD} samples per period; use step <= "
            f"{math.floor(weave.max_step(speed) * 1e7) / 1e7:g} m"
        )
    _, b, _ = seam_frame(samples.tangent, normal)
    p = samples.p + weave.offset(samples.s, speed)[:, None] * b
    p.setflags(write=False)
    return replace(samples, p=p)


def weave_infeasible(exc: Infeasible, weave: Weave, speed: float) -> Infeasible:
    """The travel-speed error of a woven seam restated for the weave: its joint, its frequency.

    On the woven path the pattern's joint rates grow with the frequency (the lateral velocity,
    acceleration and jerk go as ``f``, ``f^2``, ``f^3`` at a given amplitude); running the same
    woven path at the highest feasible speed ``v*`` is the weave at ``f v* / v``, so that is the
    highest feasible frequency at this amplitude (to the share of the joint rates the progress
    itself takes, small when the weave dominates).
    """
    if exc.feasible is None or not speed > 0.0:
        return exc
    f_max = weave.frequency * float(exc.feasible) / speed
    joint = f"q{exc.joint + 1}" if exc.joint is not None else "a joint"
    return Infeasible(
        f"the weave ({weave.pattern}, {weave.amplitude * 1e3:g} mm at {weave.frequency:g} Hz) is "
        f"beyond what {joint} can follow at {speed * 1e3:g} mm/s: the highest feasible frequency "
        f"at this amplitude is about {math.floor(f_max * 100) / 100:g} Hz (or lower the "
        f"amplitude). Detail: {exc}",
        joint=exc.joint,
        sample=exc.sample,
        feasible=f_max,
    )
