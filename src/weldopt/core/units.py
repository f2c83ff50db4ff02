"""Hints about units a person types: weldopt takes metres and radians in its files and API."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["MM_HINT", "mm_hint", "seam_mm_hint"]

MM_HINT = "did you mean mm? weldopt takes metres"
"""The hint for a position that looks like millimetres typed as metres."""


def mm_hint(p: object, reachable: Callable[[np.ndarray], bool]) -> str:
    """A hint when an unreachable position ``p`` [m] would be reachable read as millimetres.

    Args:
        p: ``(3,)`` the position as given [m].
        reachable: Whether a position [m] is within the robot's reach (the same orientation).

    Returns:
        ``" (did you mean mm? weldopt takes metres: ... m is within reach)"``, or ``""`` when
        ``p / 1000`` is not reachable either (or ``p`` is small: below 2 m no arm's figure in
        millimetres is mistaken for metres).
    """
    x = np.asarray(p, dtype=float).reshape(3)
    if not np.all(np.isfinite(x)) or float(np.abs(x).max()) < 2.0:
        return ""
    scaled = x / 1000.0
    if not reachable(scaled):
        return ""
    shown = ", ".join(f"{v:.6g}" for v in scaled)
    return f" ({MM_HINT}: [{shown}] m is within reach)"


def seam_mm_hint(waypoints: object, reachable: Callable[[np.ndarray], bool]) -> str:
    """The hint of :func:`mm_hint` for a whole seam: every waypoint read as millimetres reachable.

    For the errors a seam typed in millimetres meets before any reach is checked (a seam at
    550 m is 1000 times too long, so it hits the sample ceilings first).

    Args:
        waypoints: ``(n, 3)`` the seam's waypoints as given [m].
        reachable: Whether a position [m] is within the robot's reach.

    Returns:
        :func:`mm_hint` of the waypoint farthest from the base axes, or ``""`` when some waypoint
        divided by 1000 is out of reach (or the seam is within 2 m of the base).
    """
    pts = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(pts)):
        return ""
    far = pts[int(np.argmax(np.abs(pts).max(axis=1)))]
    return mm_hint(far, lambda _: all(reachable(p / 1000.0) for p in pts))
