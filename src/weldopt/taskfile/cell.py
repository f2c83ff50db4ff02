"""The cell keys of a task file: ``[cell]``, ``[tool].collision``, ``[[obstacle]]``, ``[sequence]``.

And a ``[workpiece]`` that is a body (``type = "box"`` or ``"mesh"``).

Part of the task reader (:mod:`weldopt.taskfile`). Everything is read in world coordinates and
mapped into the robot's base frame 0 by :func:`to_base` (the identity base transforms nothing).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from weldopt._schema import Table
from weldopt.ceilings import MAX_COORDINATE
from weldopt.core.seam import Arc, Line, Seam
from weldopt.errors import InputError
from weldopt.kinematics.positioner import Positioner
from weldopt.planning.cell.bodies import (
    BODY_TYPES,
    Body,
    Cell,
    TorchCapsule,
    load_mesh,
    pose_from,
)
from weldopt.planning.cell.solid import check_cell_triangles, is_closed
from weldopt.planning.job import Order, Reverse, SequenceOptions

__all__ = ["JOB_KEYS", "is_job", "read_torch", "read_base", "read_body", "read_cell", "to_base"]

JOB_KEYS = ("cell", "obstacle", "sequence", "positioner")
"""Top-level keys that make a task a job (as does an array of ``[[seam]]`` tables)."""


def is_job(data: dict) -> bool:
    """Whether a task file's contents use the cell keys (then it is planned as a job)."""
    tool = data.get("tool")
    seam = data.get("seam")
    return (
        any(k in data for k in JOB_KEYS)
        or isinstance(seam, list)
        or (isinstance(seam, dict) and "groove" in seam)  # welded in passes
        or (isinstance(tool, dict) and "collision" in tool)
    )


def read_torch(tool: Table | None) -> TorchCapsule:
    """``[tool].collision = {radius, stickout}`` (defaults 0.02 m, 0.015 m)."""
    d = TorchCapsule()
    if tool is None or not tool.has("collision"):
        tool is not None and tool.raw("collision", default=None)
        return d
    t = tool.sub("collision")
    assert t is not None
    o = TorchCapsule(
        radius=t.number("radius", default=d.radius, positive=True, max_abs=1.0),
        stickout=t.number("stickout", default=d.stickout, nonnegative=True, max_abs=1.0),
    )
    t.finish()
    return o


def read_base(t: Table | None) -> tuple[np.ndarray, float]:
    """``[cell]``: the robot base's pose in the world (``robot_base``) and the clearance margin [m]."""
    if t is None:
        return np.eye(4), 0.005
    margin = t.number("margin", default=0.005, nonnegative=True, max_abs=1.0)
    rb = t.sub("robot_base", default=None)
    T = np.eye(4)
    if rb is not None:
        T = pose_from(
            rb.array("translation", (3,), default=[0.0, 0.0, 0.0], max_abs=MAX_COORDINATE),
            rb.array("euler_zyx_deg", (3,), default=[0.0, 0.0, 0.0]),
        )
        rb.finish()
    t.finish()
    return T, margin


def read_body(t: Table, path: Path, name: str, kind: str) -> Body:
    """A body's table (``box``, ``sphere``, ``cylinder``, ``mesh``: a file relative to ``path``)."""
    center = t.array("center", (3,), max_abs=MAX_COORDINATE)
    T = pose_from(center, t.array("euler_zyx_deg", (3,), default=[0.0, 0.0, 0.0]))
    if kind == "box":
        size = t.array("size", (3,), max_abs=MAX_COORDINATE)
        if np.any(size <= 0):
            raise t.fail("size", "all three sides must be > 0")
        b = Body(name, kind, T, size=size)
    elif kind == "sphere":
        b = Body(name, kind, T, radius=t.number("radius", positive=True, max_abs=MAX_COORDINATE))
    elif kind == "cylinder":
        b = Body(
            name,
            kind,
            T,
            radius=t.number("radius", positive=True, max_abs=MAX_COORDINATE),
            length=t.number("length", positive=True, max_abs=MAX_COORDINATE),
        )
    else:
        ref = Path(t.string("file"))
        file = ref if ref.is_absolute() else path.parent / ref
        scale = t.number("scale", default=1.0, positive=True)
        try:
            v, f = load_mesh(file, scale)
        except InputError as exc:
            raise t.fail("file", f"body {name!r}: {exc}") from None
        far = float(np.abs(v).max())
        if far > MAX_COORDINATE:  # as every coordinate of the task: a file in mm unscaled?
            raise t.fail(
                "file",
                f"body {name!r}: mesh file {file} has a vertex {far:.6g} m from its origin "
                f"(scale = {scale:g}), more than {MAX_COORDINATE:g} m (MAX_COORDINATE); "
                "a file in mm needs scale = 0.001",
            )
        b = Body(name, kind, T, vertices=v, faces=f, solid=is_closed(v, f))
    t.finish()
    return b


def to_base(seam: Seam, T_base_world: np.ndarray) -> Seam:
    """``seam`` (world) in the robot's base frame 0."""

    def f(p: np.ndarray) -> np.ndarray:
        return T_base_world[:3, :3] @ p + T_base_world[:3, 3]

    segs: list[Line | Arc] = []
    for sg in seam.segments:
        if isinstance(sg, Line):
            segs.append(Line(f(sg.start), f(sg.end)))
        else:
            segs.append(Arc(f(sg.start), f(sg.via), f(sg.end)))
    return Seam(tuple(segs))


def read_cell(
    top: Table,
    path: Path,
    T_world_base: np.ndarray,
    margin: float,
    torch: TorchCapsule,
    plate: Body | None,
    workpiece_body: Body | None,
    positioner: Positioner | None = None,
    grooves: Sequence[Body] = (),
) -> tuple[Cell, SequenceOptions]:
    """The cell's bodies (frame 0), torch capsule and ``[sequence]``.

    Args:
        top: The top-level table (its ``[[obstacle]]`` and ``[sequence]`` are read).
        path: The task file (mesh files are relative to it).
        T_world_base: The robot base's pose in the world.
        margin: The clearance margin [m].
        torch: The torch's capsule (``[tool].collision``, :func:`read_torch`).
        plate: The plate body (world), when the workpiece is a plate.
        workpiece_body: The workpiece body (world), when it is a box or mesh.
        positioner: The ``[positioner]`` (frame 0), or ``None``; a body with ``on_positioner``
            (an obstacle's ``frame = "positioner"``) is in its table frame and stays there.
        grooves: The plates of the V and bevel grooves (world, or the table frame with
            ``on_positioner``), :func:`~weldopt.taskfile.groove.member_bodies`.
    """
    bodies: list[Body] = [b for b in (workpiece_body, plate) if b is not None]
    names = {"plate", "workpiece"}
    for t in top.tables("obstacle") if top.has("obstacle") else []:
        name = t.string("name")
        if name in names:
            raise t.fail("name", f"the name {name!r} is already used")
        names.add(name)
        frame = t.string("frame", default="world", choices=("world", "positioner"))
        if frame == "positioner" and positioner is None:
            raise t.fail("frame", 'frame = "positioner" needs a [positioner] table')
        body = read_body(t, path, name, t.string("type", choices=BODY_TYPES))
        bodies.append(dataclasses.replace(body, on_positioner=frame == "positioner"))
    for b in grooves:
        if b.name in names:
            raise top.fail(
                "obstacle", f"the name {b.name!r} is the groove's plate; rename the obstacle"
            )
        names.add(b.name)
        bodies.append(b)
    try:  # before any tree is built: the triangles of every mesh body together
        check_cell_triangles({b.name: len(b.faces) for b in bodies if b.faces is not None})
    except InputError as exc:
        raise top.fail("obstacle", str(exc)) from None
    seq_t = top.sub("sequence", default=None)
    seq = SequenceOptions()
    if seq_t is not None:
        seq = SequenceOptions(
            order=Order(seq_t.string("order", default="given", choices=tuple(Order))),
            reverse=Reverse(seq_t.string("reverse", default="allow", choices=tuple(Reverse))),
        )
        seq_t.finish()
    if not np.array_equal(T_world_base, np.eye(4)):
        inv = np.linalg.inv(T_world_base)
        bodies = [b if b.on_positioner else b.moved(inv) for b in bodies]
    cell = Cell(
        T_world_base=T_world_base,
        margin=margin,
        bodies=tuple(bodies),
        torch=torch,
        positioner=positioner,
    )
    return cell, seq
