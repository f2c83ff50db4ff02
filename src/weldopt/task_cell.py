"""The job keys of a task file: ``[cell]``, ``[tool].collision``, ``[[obstacle]]``, ``[[seam]]``, ``[sequence]``.

Read by :func:`weldopt.task.load_task` (the only task-file reader; this module is its part for
the cell). Everything is read in world coordinates and mapped into the robot's base frame 0 by
:func:`to_base` (the identity base transforms nothing).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from weldopt._schema import Table
from weldopt.ceilings import MAX_COORDINATE
from weldopt.core.seam import Arc, Line, Seam
from weldopt.core.workpiece import Workpiece
from weldopt.errors import InputError
from weldopt.planning.cell import (
    BODY_TYPES,
    Body,
    Cell,
    TorchCapsule,
    load_mesh,
    plate_body,
    pose_from,
)
from weldopt.planning.job import JobSeam, JobSpec, SequenceOptions
from weldopt.planning.sequence import REVERSE_MODES, SEQUENCE_ORDERS

__all__ = ["JOB_KEYS", "is_job", "read_torch", "read_job"]

JOB_KEYS = ("cell", "obstacle", "sequence")
"""Top-level keys that make a task a job (as does an array of ``[[seam]]`` tables)."""


def is_job(data: dict) -> bool:
    """Whether a task file's contents use the cell keys (then it is planned as a job)."""
    tool = data.get("tool")
    return (
        any(k in data for k in JOB_KEYS)
        or isinstance(data.get("seam"), list)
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


def _base(t: Table | None) -> tuple[np.ndarray, float]:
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


def _body(t: Table, path: Path, name: str, kind: str) -> Body:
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
        b = Body(name, kind, T, vertices=v, faces=f)
    t.finish()
    return b


def _seams(top: Table, read_one) -> list[JobSeam]:  # type: ignore[no-untyped-def]
    raw = top.raw("seam")
    one = None if isinstance(raw, list) else top.sub("seam")
    tables = top.tables("seam") if one is None else [one]
    if not tables:
        raise top.fail("seam", "at least one [[seam]] table is needed")
    out: list[JobSeam] = []
    for k, t in enumerate(tables):
        default = "seam" if len(tables) == 1 else f"seam{k + 1}"
        name = t.string("name", default=default)
        if not name.strip() or "," in name or "\n" in name:
            raise t.fail("name", f"must be a non-empty name without commas, got {name!r}")
        if any(j.name == name for j in out):
            raise t.fail("name", f"the name {name!r} is used by an earlier seam")
        seam, R, speed, step = read_one(t)
        out.append(JobSeam(name, seam, R, speed, step))
    return out


def _move_seam(seam: Seam, cell: Cell) -> Seam:
    f = cell.to_base
    segs: list[Line | Arc] = []
    for sg in seam.segments:
        if isinstance(sg, Line):
            segs.append(Line(f(sg.start), f(sg.end)))
        else:
            segs.append(Arc(f(sg.start), f(sg.via), f(sg.end)))
    return Seam(tuple(segs))


def read_job(
    top: Table, path: Path, read_one, tool: Table | None, workpiece_t: Table | None, make_workpiece
) -> tuple[JobSpec, Workpiece]:  # type: ignore[no-untyped-def]
    """Read the job keys (world coordinates) and map the seams, workpiece and bodies into frame 0.

    Args:
        top: The top-level table.
        path: The task file (mesh files are relative to it).
        read_one: ``read_one(seam_table) -> (Seam, R, speed, step)``, the single-seam reader.
        tool: The ``[tool]`` table (its ``collision`` is read here), or ``None``.
        workpiece_t: The ``[workpiece]`` table, or ``None``.
        make_workpiece: ``make_workpiece(table, seam, R) -> Workpiece``, the plate reader.

    Returns:
        The job (frame 0) and the workpiece (frame 0).
    """
    T, margin = _base(top.sub("cell", default=None))
    torch = read_torch(tool)
    seams = _seams(top, read_one)
    kind = "plate"
    wp_body: Body | None = None
    if workpiece_t is not None and workpiece_t.has("type"):
        kind = workpiece_t.string("type", choices=("plate", "box", "mesh"))
    if kind == "plate":
        wp = make_workpiece(workpiece_t, seams[0].seam, seams[0].orientation)
    else:
        assert workpiece_t is not None
        wp_body = _body(workpiece_t, path, "workpiece", kind)  # finishes the table
        first = seams[0]
        wp = Workpiece(point=first.seam.waypoints[0], normal=-first.orientation[:, 2])
    bodies: list[Body] = []
    if wp_body is not None:
        bodies.append(wp_body)
    else:
        # the plate swept over its [workpiece.motion] (offsets along the normal, all bounded)
        lo, hi = wp.motion.offset_range()
        bodies.append(
            plate_body(wp.point + hi * wp.normal, wp.normal, wp.size, wp.thickness + hi - lo)
        )
    names = {"plate", "workpiece"}
    for t in top.tables("obstacle") if top.has("obstacle") else []:
        name = t.string("name")
        if name in names:
            raise t.fail("name", f"the name {name!r} is already used")
        names.add(name)
        bodies.append(_body(t, path, name, t.string("type", choices=BODY_TYPES)))
    seq_t = top.sub("sequence", default=None)
    seq = SequenceOptions()
    if seq_t is not None:
        seq = SequenceOptions(
            order=seq_t.string("order", default="given", choices=SEQUENCE_ORDERS),
            reverse=seq_t.string("reverse", default="allow", choices=REVERSE_MODES),
        )
        seq_t.finish()
    cell = Cell(T_world_base=T, margin=margin, bodies=(), torch=torch)
    if not cell.identity_base:
        inv = np.linalg.inv(T)
        seams = [
            JobSeam(
                j.name,
                _move_seam(j.seam, cell),
                cell.rotation_to_base(j.orientation),
                j.speed,
                j.step,
            )
            for j in seams
        ]
        wp = Workpiece(
            point=cell.to_base(wp.point),
            normal=cell.rotation_to_base(wp.normal),
            size=wp.size,
            thickness=wp.thickness,
            motion=wp.motion,
        )
        bodies = [b.moved(inv) for b in bodies]
    cell = Cell(T_world_base=T, margin=margin, bodies=tuple(bodies), torch=torch)
    return JobSpec(cell=cell, seams=tuple(seams), sequence=seq), wp
