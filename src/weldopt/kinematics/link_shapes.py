"""Collision shapes a robot description gives for its links (plain data, no coal objects).

A robot file's ``[[joint]] collision`` capsules, or a URDF's ``<collision>`` elements, become
:class:`LinkShape` values carried by a joint, each posed in that joint's MDH frame.
:mod:`weldopt.planning.cell.collision` turns them into coal geometry; a joint that has shapes here
carries those instead of the capsules generated from the MDH rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weldopt.core.arrays import readonly

__all__ = ["SHAPE_KINDS", "LinkShape", "capsule_between"]

SHAPE_KINDS = ("capsule", "cylinder", "box", "sphere", "mesh")
"""The kinds of robot collision shape."""


@dataclass(frozen=True)
class LinkShape:
    """A collision shape rigidly carried by a joint.

    Attributes:
        name: The part's name in messages and reports (``"joint4"``, ``"forearm"``...).
        joint: The joint carrying it, ``0`` (the base, frame 0) to ``6``; its pose is in that
            joint's MDH frame ``i`` (which turns with joint ``i``).
        kind: One of :data:`SHAPE_KINDS`.
        T_joint_shape: ``(4, 4)`` pose of the shape in frame ``i``; a capsule's or cylinder's
            axis is the local z, centred on the origin.
        radius: Capsule, cylinder or sphere radius [m].
        length: Capsule (between the cap centres) or cylinder length [m].
        size: ``(3,)`` full side lengths of a box [m].
        vertices: ``(V, 3)`` mesh vertices in the shape frame [m].
        faces: ``(F, 3)`` mesh triangles (vertex indices).
    """

    name: str
    joint: int
    kind: str
    T_joint_shape: np.ndarray
    radius: float = 0.0
    length: float = 0.0
    size: np.ndarray | None = None
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.kind not in SHAPE_KINDS:
            raise ValueError(
                f"shape {self.name!r}: unknown kind {self.kind!r}; one of {SHAPE_KINDS}"
            )
        if not 0 <= self.joint <= 6:
            raise ValueError(f"shape {self.name!r}: joint {self.joint} is not 0..6")
        object.__setattr__(self, "T_joint_shape", readonly(np.array(self.T_joint_shape, float)))

    def reach(self) -> float:
        """Largest distance of a point of the shape from the joint frame's origin [m]."""
        T = self.T_joint_shape
        c, R = T[:3, 3], T[:3, :3]
        if self.kind in ("capsule", "cylinder"):
            half = self.length / 2.0
            z = R[:, 2]
            return float(max(np.linalg.norm(c + half * z), np.linalg.norm(c - half * z))) + (
                self.radius
            )
        if self.kind == "sphere":
            return float(np.linalg.norm(c)) + self.radius
        if self.kind == "box":
            assert self.size is not None
            corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
            pts = c + (corners * (np.asarray(self.size) / 2.0)) @ R.T
            return float(np.linalg.norm(pts, axis=1).max())
        assert self.vertices is not None
        return float(np.linalg.norm(c + np.asarray(self.vertices) @ R.T, axis=1).max())


def capsule_between(
    name: str, joint: int, a: np.ndarray, b: np.ndarray, radius: float
) -> LinkShape:
    """A capsule of ``radius`` [m] whose segment runs from ``a`` to ``b`` (frame ``joint``) [m]."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    v = b - a
    n = float(np.linalg.norm(v))
    z = v / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    hint = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(hint, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (a + b) / 2.0
    return LinkShape(name, joint, "capsule", T, radius=float(radius), length=n)
