"""The welding seam as a CasADi NLP solved by IPOPT, seeded by the analytic IK branches."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .seam import SeamSamples

__all__ = ["PathResult"]


@dataclass(frozen=True)
class PathResult:
    """The joint path along the seam, verified after the solve.

    Attributes:
        status: ``"ok"`` when the path meets the position and orientation tolerances and the
            limits; otherwise a short failure word (``"solver_failed"``, ``"tolerance"``, ...).
        ipopt_status: IPOPT's own return status.
        branch: Label of the IK branch the solve was seeded from.
        s: ``(N,)`` arc length of each sample [m].
        q: ``(N, 6)`` joint positions [rad].
        samples: The seam samples (targets).
        iterations: IPOPT iterations.
        build_time_s: Time to build the NLP [s].
        solve_time_s: Time of the IPOPT solve [s].
        objective: Final objective value.
        max_position_error_m: Largest TCP position error over the samples [m] (true FK).
        max_orientation_error_rad: Largest orientation error [rad]: the rotation angle between
            target and reached orientation (``"fixed"``), or the angle between torch axes
            (``"tool_axis"``).
        message: Human-readable explanation, naming the sample/waypoint on failure.
        extras: Mode-specific figures (e.g. the joint motion saved by ``tool_axis``).
    """

    status: str
    ipopt_status: str
    branch: str
    s: np.ndarray
    q: np.ndarray
    samples: SeamSamples
    iterations: int
    build_time_s: float
    solve_time_s: float
    objective: float
    max_position_error_m: float
    max_orientation_error_rad: float
    message: str = ""
    extras: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the path is verified."""
        return self.status == "ok"
