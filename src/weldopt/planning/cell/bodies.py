"""The welding cell: where the robot stands, the bodies around it, the torch's collision capsule.

All task coordinates are world coordinates; the robot's base frame 0 sits at
``T_world_base`` (``[cell] robot_base``). The planner works in frame 0 (IK, the seam NLP, the
time law), so the task reader maps seams and the workpiece into frame 0 once
(:meth:`Cell.to_base`), and every :class:`Body` here is stored with its pose in frame 0 too
(``T_0_body``). With the identity base nothing is transformed (a task without ``[cell]``
plans exactly as before).

Bodies are plain data (no coal objects): a box (full side lengths ``size``), a cylinder (axis
along the body's local z, ``radius``, ``length``), a sphere (``radius``) or a triangle mesh
(``vertices``, ``faces`` in the body frame, already scaled). :mod:`weldopt.planning.cell.collision`
turns them into coal geometry.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from weldopt.core.rotations import rotation_from_euler_zyx
from weldopt.core.workpiece import plate_rotation
from weldopt.errors import InputError

if TYPE_CHECKING:
    from weldopt.kinematics.positioner import Positioner

__all__ = [
    "BODY_TYPES",
    "BodyKind",
    "Body",
    "TorchCapsule",
    "Cell",
    "plate_body",
    "load_mesh",
    "pose_from",
]


class BodyKind(StrEnum):
    """A body's shape (``type`` of an ``[[obstacle]]`` and of a non-plate ``[workpiece]``)."""

    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"
    MESH = "mesh"


BODY_TYPES = tuple(k.value for k in BodyKind)
"""The ``type`` values of an ``[[obstacle]]`` (and of a non-plate ``[workpiece]``)."""


def pose_from(translation: np.ndarray, euler_zyx_deg: np.ndarray) -> np.ndarray:
    """``(4, 4)`` pose from a translation [m] and Euler ZYX angles [deg] (``R = Rz Ry Rx``)."""
    T = np.eye(4)
    a, b, g = np.radians(np.asarray(euler_zyx_deg, dtype=float))
    T[:3, :3] = rotation_from_euler_zyx(float(a), float(b), float(g))
    T[:3, 3] = np.asarray(translation, dtype=float)
    return T


@dataclass(frozen=True)
class Body:
    """A fixed body of the cell.

    Attributes:
        name: Its name (``"plate"``, ``"workpiece"``, or the obstacle's ``name``).
        kind: One of :data:`BODY_TYPES`.
        T_0_body: ``(4, 4)`` pose of the body's frame in the robot's base frame 0.
        size: ``(3,)`` full side lengths of a box [m].
        radius: Radius of a cylinder or sphere [m].
        length: Length of a cylinder along its local z [m].
        vertices: ``(V, 3)`` mesh vertices in the body frame [m].
        faces: ``(F, 3)`` vertex indices of the mesh triangles.
        on_positioner: The body is carried by the cell's positioner (``frame = "positioner"``):
            ``T_0_body`` is then its pose in the positioner's table frame, which moves.
        solid: A mesh that closes a volume (a robot part inside it is a collision), or an open
            one (a surface); ``None``: decided from the triangles when the collision model is
            built (:func:`weldopt.planning.cell.solid.is_closed`).
    """

    name: str
    kind: str
    T_0_body: np.ndarray
    size: np.ndarray | None = None
    radius: float = 0.0
    length: float = 0.0
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    on_positioner: bool = False
    solid: bool | None = None

    def __post_init__(self) -> None:
        if self.kind not in BODY_TYPES:
            raise InputError(f"body {self.name!r}: unknown type {self.kind!r}; one of {BODY_TYPES}")

    def moved(self, T_a_0: np.ndarray) -> Body:
        """The same body with its pose premultiplied by ``T_a_0``."""
        return dataclasses.replace(self, T_0_body=np.asarray(T_a_0) @ self.T_0_body)


@dataclass(frozen=True)
class TorchCapsule:
    """``[tool].collision``: the torch as a capsule along the tool axis ending before the TCP.

    Attributes:
        radius: Capsule radius [m].
        stickout: Length before the TCP that may touch the workpiece [m]: the capsule's
            segment ends ``stickout + radius`` before the tip, so its cap ends ``stickout``
            before it.
    """

    radius: float = 0.02
    stickout: float = 0.015


@dataclass(frozen=True)
class Cell:
    """The ``[cell]`` table and the bodies of the task.

    Attributes:
        T_world_base: ``(4, 4)`` pose of the robot's base frame 0 in the world.
        margin: Required clearance between the robot/torch and any body [m].
        bodies: The fixed bodies, poses in frame 0.
        torch: The torch capsule.
        positioner: The positioner carrying the part, or ``None``; bodies with
            ``on_positioner`` move with its table, and its axes' shapes are bodies too.
    """

    T_world_base: np.ndarray = field(default_factory=lambda: np.eye(4))
    margin: float = 0.005
    bodies: tuple[Body, ...] = ()
    torch: TorchCapsule = field(default_factory=TorchCapsule)
    positioner: Positioner | None = None

    @property
    def identity_base(self) -> bool:
        """True when the base frame is the world frame (nothing to transform)."""
        return bool(np.array_equal(self.T_world_base, np.eye(4)))

    def to_base(self, p_world: np.ndarray) -> np.ndarray:
        """Points ``(..., 3)`` from the world into frame 0."""
        T = np.linalg.inv(self.T_world_base)
        return np.asarray(p_world, dtype=float) @ T[:3, :3].T + T[:3, 3]

    def rotation_to_base(self, R_world: np.ndarray) -> np.ndarray:
        """A rotation (or direction ``(3,)``) from the world into frame 0."""
        return self.T_world_base[:3, :3].T @ np.asarray(R_world, dtype=float)


def plate_body(
    point: np.ndarray, normal: np.ndarray, size: np.ndarray, thickness: float, name: str = "plate"
) -> Body:
    """The plate as a box: ``size`` in the plate, ``thickness`` behind the surface, centred on ``point``.

    Args:
        point: ``(3,)`` a point of the surface, the centre of the face [m, frame 0].
        normal: ``(3,)`` unit normal towards the torch.
        size: ``(2,)`` width and height [m].
        thickness: [m].
        name: The body's name.
    """
    R = plate_rotation(normal)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(point, dtype=float) - R[:, 2] * thickness / 2.0
    return Body(name, "box", T, size=np.array([size[0], size[1], thickness], dtype=float))


_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
"""A binary STL's triangle record (50 bytes, after its 84-byte header)."""


def load_mesh(path: Path, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Read an STL or OBJ triangle mesh: the vertices and triangles trimesh's ``load`` gives.

    A binary STL (its header's triangle count fits its size: what trimesh reads as binary) is
    read here with numpy, as trimesh would: the triangles with a non-finite corner left out,
    the corners merged on trimesh's grid, in trimesh's order
    (:func:`~weldopt.planning.cell.solid.merge_vertices`); anything else by trimesh.

    Args:
        path: The file.
        scale: Factor applied to the vertices (e.g. 0.001 for a file in mm).

    Returns:
        ``(vertices (V, 3) [m], faces (F, 3))``.

    Raises:
        InputError: The file is missing, not a regular file, unreadable, holds no
            triangles, more than :data:`~weldopt.planning.cell.solid.MAX_MESH_TRIANGLES` (a
            binary STL, whatever its header's text, is refused from its header, before it is
            read), or a vertex beyond the merge's grid (:data:`MERGE_RANGE_M`, in the
            file's units: trimesh would collapse the vertices).
    """
    if not path.is_file():  # a directory or a FIFO (never opened: it would block) too
        what = "is not a regular file" if path.exists() else "does not exist"
        raise InputError(f"mesh file {path} {what}")
    if path.suffix.lower() not in (".stl", ".obj"):
        raise InputError(f"mesh file {path}: expected an .stl or .obj file")
    from weldopt.planning.cell.solid import check_mesh_triangles

    try:  # a binary STL says its triangles in its header: before loading
        with path.open("rb") as fh:
            head = fh.read(84)
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(f"mesh file {path} is not readable: {exc.strerror or exc}") from None
    n = int.from_bytes(head[80:84], "little") if len(head) == 84 else -1
    binary = path.suffix.lower() == ".stl" and n >= 0 and 84 + 50 * n == size
    if binary:  # a header starting with "solid" too: the size decides, as for trimesh
        check_mesh_triangles(n, f"mesh file {path}")
        v, f = _binary_stl(path, n)
    else:
        v, f = _trimesh_load(path)
    if v.ndim != 2 or len(v) < 3 or f.ndim != 2 or len(f) < 1 or not np.all(np.isfinite(v)):
        hint = ""
        if path.suffix.lower() == ".stl" and n >= 0 and not head.startswith(b"solid"):
            hint = (
                f"; read as a binary STL its header says {n:,} triangles, "
                f"{84 + 50 * n:,} bytes, but the file has {size:,} (truncated or padded?)"
            )
        raise InputError(f"mesh file {path} holds no triangles (not a mesh){hint}")
    check_mesh_triangles(len(f), f"mesh file {path}")
    if not binary:  # a binary STL's corners were checked before their merge (_binary_stl)
        _check_extent(path, v)
    return v * float(scale), f


MERGE_RANGE_M = float(2**63) / 10.0**8
"""Coordinates [file units] the vertex merge can take: on its 1e-8 grid as int64 (beyond,
trimesh's merge and :func:`~weldopt.planning.cell.solid.merge_vertices` overflow and collapse
distinct vertices into one)."""


def _check_extent(path: Path, vertices: np.ndarray) -> None:
    """Refuse vertices beyond :data:`MERGE_RANGE_M` (in the file's units): they would collapse."""
    far = float(np.abs(vertices).max()) if len(vertices) else 0.0
    if far >= MERGE_RANGE_M:
        raise InputError(
            f"mesh file {path} has a vertex coordinate of {far:.6g}, beyond the "
            f"{MERGE_RANGE_M:.3g} the vertex merge takes (its 1e-8 grid as 64-bit integers)"
        )


def _binary_stl(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A binary STL of ``n`` triangles as trimesh loads it (``process=True``).

    Its coordinates are checked (:func:`_check_extent`) before the merge.
    """
    from weldopt.planning.cell.solid import merge_vertices

    try:
        records = np.fromfile(path, dtype=_STL_RECORD, count=n, offset=84)
    except (OSError, ValueError) as exc:
        raise InputError(f"mesh file {path} is not a readable mesh: {exc}") from None
    corners = records["corners"].astype(float).reshape(-1, 3)
    finite = np.isfinite(corners).all(axis=1).reshape(-1, 3).all(axis=1)
    if not finite.all():  # trimesh drops the triangles with a non-finite corner
        corners = corners.reshape(-1, 3, 3)[finite].reshape(-1, 3)
    if len(corners) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    _check_extent(path, corners)
    v, inverse = merge_vertices(corners)
    return v, inverse.reshape(-1, 3)


def _trimesh_load(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices, faces)`` of any mesh file trimesh reads (``force="mesh"``)."""
    import warnings

    import trimesh

    try:
        with warnings.catch_warnings():  # numpy's cast warnings from trimesh's vertex merge
            warnings.simplefilter("ignore", RuntimeWarning)  # (huge coordinates: refused below)
            mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many types on garbage
        raise InputError(f"mesh file {path} is not a readable mesh: {exc}") from None
    v = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    f = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    return v, f
