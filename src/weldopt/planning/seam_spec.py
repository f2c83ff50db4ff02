"""One seam of a task, as every stage reads it: geometry, torch, weave, corners, timeline, branch.

A task is a list of these (:class:`weldopt.taskfile.Task`); a file's ``[seam]`` table is the
one-seam case of ``[[seam]]``, read by the same reader into the same value, so a seam says the
same in a cell as alone. Coordinates are in the robot's base frame 0 (the task reader maps a
cell's world coordinates there).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from weldopt.core.blend import (
    BlendCorner,
    OrientationWindow,
    blend_corners,
    frame_tangents,
    orientation_windows,
)
from weldopt.core.seam import Arc, Line, Seam, SeamSamples, discretize
from weldopt.core.torch_angles import TorchAngles
from weldopt.core.weave import Weave, weave_samples
from weldopt.planning.seam.timeline import TimingOptions

__all__ = ["Corners", "SeamSpec", "BLEND_MAX_TURN", "reversed_seam"]

BLEND_MAX_TURN = 0.025
"""Largest turn between samples on a blended corner's arc [rad]."""


class Corners(StrEnum):
    """What the torch does at a polyline corner (``corners``)."""

    STOP = "stop"
    """It comes to rest at the corner; each piece is timed like a whole seam."""
    BLEND = "blend"
    """The corner is replaced by a tangent arc of ``blend_radius``; the travel speed is held."""


def reversed_seam(seam: Seam) -> Seam:
    """The same seam run from its end to its start."""
    segs: list[Line | Arc] = []
    for sg in seam.segments[::-1]:
        segs.append(
            Line(sg.end, sg.start) if isinstance(sg, Line) else Arc(sg.end, sg.via, sg.start)
        )
    return Seam(tuple(segs))


@dataclass(frozen=True)
class SeamSpec:
    """One seam to weld (frame 0).

    Attributes:
        name: Its name (``[[seam]] name``; ``"seam"`` for a file's one ``[seam]``).
        seam: The geometry welded [m]: the blended seam when ``blends`` are given.
        orientation: ``(3, 3)`` torch orientation ``R_0_tcp`` held along the seam; with torch
            angles, the first sample's.
        speed: Travel speed [m/s] (the progress along the seam for a woven seam).
        step: Discretisation step [m].
        normal: ``(3,)`` unit normal of the plate the torch angles and the weave are measured
            from (frame 0).
        timing: This seam's time-law options: the task's ``[timing]`` and ``[process]`` with the
            seam's own ``corners``, ``blend_radius`` and ``[seam.process]`` values.
        torch: The torch by its work, travel and roll angles, or ``None`` (``orientation`` held).
        weave: The weave, or ``None``.
        blends: The blended corners (``corners = "blend"``).
        polyline: ``(M, 3)`` the waypoints as written, before blending [m].
        written: The geometry as written (before blending); ``seam`` when nothing is blended.
        branch: The seam's own IK branch label (``[[seam]] branch``), or ``None``.
        reversed: Whether this is the seam run from its end (a job's ``reverse = "allow"``).
    """

    name: str
    seam: Seam
    orientation: np.ndarray
    speed: float
    step: float
    normal: np.ndarray
    timing: TimingOptions = dataclasses.field(default_factory=TimingOptions)
    torch: TorchAngles | None = None
    weave: Weave | None = None
    blends: tuple[BlendCorner, ...] = ()
    polyline: np.ndarray | None = None
    written: Seam | None = None
    branch: str | None = None
    reversed: bool = False

    @property
    def label(self) -> str:
        """How messages name the seam: ``seam 'upper'`` (``(reversed)`` when run backwards)."""
        return f"seam {self.name!r}" + (" (reversed)" if self.reversed else "")

    def samples(self) -> SeamSamples:
        """The discretised seam (:func:`weldopt.core.seam.discretize`).

        With torch angles, each sample's orientation is built in its seam frame
        (:func:`weldopt.core.torch_angles.torch_orientation`); with a weave, the positions are
        moved across the seam (:func:`weldopt.core.weave.weave_samples`), ``s`` stays the
        along-seam progress. On blended corners the step is refined so that the tangent turns
        at most :data:`BLEND_MAX_TURN` between samples.
        """
        step, turn = self.step, None
        if self.blends:  # the spline of q(s) must follow the arcs and the curvature jumps closely
            turn = BLEND_MAX_TURN
            step = min(step, min(c.radius for c in self.blends) * BLEND_MAX_TURN)
        out = discretize(self.seam, self.orientation, step, max_turn=turn)
        if self.torch is not None:
            frame = frame_tangents(out.s, out.tangent, self.orientation_windows)
            R = self.torch.orientations(frame, self.normal)
            R.setflags(write=False)
            out = dataclasses.replace(out, R=R)
        if self.weave is not None:
            out = weave_samples(out, self.weave, self.speed, self.normal)
        return out

    @property
    def orientation_windows(self) -> tuple[OrientationWindow, ...]:
        """Where the torch turns around each blended corner (torch angles only; else none).

        Inside a window the torch's seam frame turns smoothly from one leg's direction to the
        next (:func:`weldopt.core.blend.frame_tangents`): the realised work and travel angles
        change there by design; outside they are the nominal ones.
        """
        if self.torch is None or not self.blends:
            return ()
        return orientation_windows(self.seam.length, self.blends, self.timing.orientation_zone)

    def run_reversed(self) -> SeamSpec:
        """The same seam welded from its end to its start (angles kept relative to the travel)."""
        written = reversed_seam(self.written or self.seam)
        seam, blends = written, tuple[BlendCorner, ...]()
        if self.blends:
            seam, blends = blend_corners(written, self.blends[0].radius)
        return dataclasses.replace(
            self,
            seam=seam,
            blends=blends,
            written=written,
            polyline=None if self.polyline is None else self.polyline[::-1].copy(),
            reversed=not self.reversed,
        )
