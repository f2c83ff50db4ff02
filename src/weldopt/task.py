"""Task files (TOML): the seam, the torch, the workpiece, and the options of every stage.

The schema is documented in ``docs/task-file.md``. Every key is checked and unknown keys are
rejected; each error is a :class:`~weldopt.errors.TaskFileError` naming the file and the field.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from weldopt import ceilings
from weldopt._schema import Table, read_toml
from weldopt.ceilings import MAX_COORDINATE, count_text, round_up
from weldopt.core.blend import BlendCorner, blend_corners
from weldopt.core.rotations import check_rotation
from weldopt.core.seam import Arc, Line, Seam, SeamSamples, discretize, sample_count, smallest_step
from weldopt.core.torch_angles import MAX_TORCH_ANGLE_DEG, TorchAngles
from weldopt.core.weave import WEAVE_PATTERNS, Weave, weave_samples
from weldopt.core.workpiece import MOTION_KINDS, PlaneMotion, Workpiece
from weldopt.errors import InputError, RobotFileError, TaskFileError, WeldoptError
from weldopt.export.options import ExportOptions
from weldopt.kinematics.robot import Robot
from weldopt.kinematics.robot_file import load_robot, read_tool
from weldopt.planning.seam_nlp import ORIENTATION_MODES, OptimizeOptions
from weldopt.planning.timeline import TimingOptions
from weldopt.resources import bundled_examples, example_path, find_example
from weldopt.simulation.contact import CONTACT_LAWS, ContactParams
from weldopt.simulation.simulate import SimulationOptions
from weldopt.task_cell import is_job, read_job

if TYPE_CHECKING:
    from weldopt.planning.job import JobSpec

__all__ = [
    "Task",
    "Workpiece",
    "PlaneMotion",
    "OptimizeOptions",
    "TimingOptions",
    "ContactParams",
    "SimulationOptions",
    "load_task",
    "task_from_data",
    "ORIENTATION_MODES",
    "CONTACT_LAWS",
    "MOTION_KINDS",
]


@dataclass(frozen=True)
class Task:
    """A welding task.

    Attributes:
        path: The task file, or ``None``.
        robot: The robot, with the task's ``[tool]`` applied when given.
        seam: The seam geometry.
        orientation: ``(3, 3)`` torch orientation ``R_0_tcp`` held along the seam.
        speed: Travel speed [m/s].
        step: Discretisation step [m].
        workpiece: The workpiece plate.
        optimize: NLP options.
        timing: Time-law options.
        contact: Contact law (``None`` when the task has no ``[contact]`` table).
        simulation: Simulation options.
        job: The cell and its seams (frame 0) when the task uses the cell keys (``[cell]``,
            ``[[obstacle]]``, ``[[seam]]``, ``[sequence]``, ``[tool].collision``); then
            ``seam`` .. ``step`` are the first seam's, and every coordinate is in frame 0.
        torch: The torch given by its work, travel and roll angles (``[seam] work_angle_deg``
            ...), else ``None`` (the ``orientation`` matrix is held; with angles, ``orientation``
            is the first sample's).
        weave: The ``[seam.weave]`` table, or ``None``.
        blends: The blended corners (``[timing] corners = "blend"``); ``seam`` is then the
            blended seam.
        polyline: ``(M, 3)`` the seam's waypoints as written (before blending) [m].
        export: Vendor choices of ``weldopt export`` (the ``[export]`` table).
    """

    path: Path | None
    robot: Robot
    seam: Seam
    orientation: np.ndarray
    speed: float
    step: float
    workpiece: Workpiece
    optimize: OptimizeOptions = field(default_factory=OptimizeOptions)
    timing: TimingOptions = field(default_factory=TimingOptions)
    contact: ContactParams | None = None
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    job: JobSpec | None = None
    torch: TorchAngles | None = None
    weave: Weave | None = None
    blends: tuple[BlendCorner, ...] = ()
    polyline: np.ndarray | None = None
    export: ExportOptions = field(default_factory=ExportOptions)

    def samples(self) -> SeamSamples:
        """The discretised seam (:func:`weldopt.core.seam.discretize`).

        With torch angles, each sample's orientation is built in its seam frame
        (:func:`weldopt.core.torch_angles.torch_orientation`); with a weave, the positions are
        moved across the seam (:func:`weldopt.core.weave.weave_samples`), ``s`` stays the
        along-seam progress.
        """
        import dataclasses

        step, turn = self.step, None
        if self.blends:  # the spline of q(s) must follow the arcs and the curvature jumps closely
            turn = BLEND_MAX_TURN
            step = min(step, min(c.radius for c in self.blends) * BLEND_MAX_TURN)
        out = discretize(self.seam, self.orientation, step, max_turn=turn)
        if self.torch is not None:
            R = self.torch.orientations(out.tangent, self.workpiece.normal)
            R.setflags(write=False)
            out = dataclasses.replace(out, R=R)
        if self.weave is not None:
            out = weave_samples(out, self.weave, self.speed, self.workpiece.normal)
        return out

    @property
    def min_duration(self) -> float:
        """A lower bound of the planned trajectory's duration [s], known before planning.

        The weld at the travel speed, the approach and retract lines (each ``standoff`` long) at
        the approach speed, and the dwells (the moves from and to home and the corner stops only
        add to it); used to refuse, before any work, a ``dt`` that would ask for too many
        trajectory samples or simulation steps.
        """
        return _min_duration(self.seam.length, self.speed, self.timing)

    @property
    def frame(self) -> str:
        """The robot frame the seam is given for: ``"tcp"`` (identical to the flange without a tool)."""
        return "tcp"


def load_task(path: str | Path | None = None) -> Task:
    """Read and validate a task file.

    Args:
        path: The TOML file, or the name of a bundled example (``"seam_line"``, with or
            without ``.toml``: :func:`weldopt.resources.find_example`); ``None`` for the
            bundled ``seam_line.toml``.

    Returns:
        The task.

    Raises:
        TaskFileError: The file is missing (the message lists the bundled examples) or
            malformed; the message names the file and field.
    """
    path = example_path() if path is None else _task_path(path)
    return task_from_data(read_toml(path, TaskFileError), path)


def task_from_data(
    data: dict, path: Path, *, robot_loader: Callable[[str | Path], Robot] = load_robot
) -> Task:
    """Build and validate a task from a task file's parsed TOML data.

    Every check of :func:`load_task` applies (it reads the file and calls this); a study
    (:mod:`weldopt.study`) changes values in the data and builds each point's task here.

    Args:
        data: The parsed TOML (as :func:`tomllib.loads` returns it).
        path: The file the data stands for: errors name it, and a relative ``robot`` is
            resolved against its folder.
        robot_loader: Reads the ``robot`` (a file or a bundled name) into a robot; default
            :func:`~weldopt.kinematics.robot_file.load_robot`. A study's worker passes one that
            keeps the robots it has read (:func:`weldopt.study.point.cached_robot`).

    Returns:
        The task (``path`` as given).

    Raises:
        TaskFileError: A value is missing or malformed; the message names the file and field.
    """
    top = Table(data, path, "", TaskFileError)
    robot = _robot(top, path, robot_loader)
    top.string("name", default="")
    top.string("description", default="")
    job = None
    if is_job(data):  # [cell], [[obstacle]], [[seam]], [sequence], [tool].collision
        tool = top.sub("tool", default=None)
        wp_t = top.sub("workpiece", default=None)
        job, workpiece = read_job(
            top,
            path,
            lambda t: _seam_table(t, lambda: _tooled(robot, top)),
            tool,
            wp_t,
            _workpiece,
        )
        first = job.seams[0]
        seam, R, speed, step = first.seam, first.orientation, first.speed, first.step
        if tool is not None:
            robot = robot.with_tool(read_tool(tool, base=robot.T_flange_tcp))
        polyline, torch, weave = seam.waypoints, None, None
    else:
        seam_t = top.sub("seam")
        assert seam_t is not None  # required: sub() without a default raises when it is missing
        seam = _seam(seam_t)
        polyline = seam.waypoints
        torch = _torch_angles(seam_t)
        R = seam_t.array("orientation", (3, 3), default=None if torch else _REQUIRED)
        if R is not None:
            try:
                check_rotation(R, "orientation")
            except InputError as exc:
                raise seam_t.fail("orientation", str(exc)) from None
        speed = _speed(seam_t)
        step = seam_t.number("step", positive=True)
        weave = _weave(seam_t.sub("weave", default=None), speed, step)
        _check_sample_count(seam_t, seam, step, lambda: _mm_hint(_tooled(robot, top), seam, R))
        seam_t.finish()
        tool = top.sub("tool", default=None)
        if tool is not None:
            robot = robot.with_tool(read_tool(tool, base=robot.T_flange_tcp))
        wp_t = top.sub("workpiece", default=None)
        if torch is not None and (wp_t is None or not wp_t.has("normal")):
            raise seam_t.fail(
                "work_angle_deg",
                "torch angles are measured from the plate: give [workpiece].normal",
            )
        if R is None:
            assert wp_t is not None and torch is not None
            normal = _unit(wp_t, "normal")
            R = torch.orientations(seam.segments[0].tangent(np.zeros(1)), normal)[0]
        workpiece = _workpiece(wp_t, seam, R)
    optimize = _optimize(top.sub("optimize", default=None))
    timing = _timing(top.sub("timing", default=None), robot, top.sub("process", default=None))
    blends: tuple[BlendCorner, ...] = ()
    if timing.corners == "blend":
        if job is not None:
            raise TaskFileError(
                path,
                "timing.corners",
                '"blend" is not available yet for a job of several seams ([[seam]] or the cell '
                'keys); use "stop"',
            )
        try:
            seam, blends = blend_corners(seam, float(timing.blend_radius or 0.0))
        except InputError as exc:
            raise TaskFileError(path, "timing.blend_radius", str(exc)) from None
    contact = _contact(top.sub("contact", default=None))
    simulation = _simulation(top.sub("simulation", default=None))
    export = _export(top.sub("export", default=None))
    top.finish()
    try:
        _check_durations(path, seam.length, speed, timing, top, simulation)
    except TaskFileError as exc:  # a seam typed in mm is 1000 times too long: say so here too
        hint = _mm_hint(robot, seam, R)
        if not hint:
            raise
        raise TaskFileError(exc.path, exc.field, f"{exc.reason}{hint}") from None
    return Task(
        path=path,
        robot=robot,
        seam=seam,
        orientation=R,
        speed=speed,
        step=step,
        workpiece=workpiece,
        optimize=optimize,
        timing=timing,
        contact=contact,
        simulation=simulation,
        job=job,
        torch=torch,
        weave=weave,
        blends=blends,
        polyline=polyline,
        export=export,
    )


def _check_sample_count(
    seam_t: Table, seam: Seam, step: float, hint: Callable[[], str] | None = None
) -> None:
    """Refuse a step that asks for more than MAX_SAMPLES_PER_SEAM samples (before sampling).

    ``hint`` words the millimetre hint (:func:`_mm_hint`), asked for only when refusing.
    """
    n = sample_count(seam, step)
    if n > ceilings.MAX_SAMPLES_PER_SEAM:
        raise seam_t.fail(
            "step",
            f"a step of {step:g} m on the {seam.length:.6g} m seam asks for {count_text(n)} samples, "
            f"more than the ceiling of {ceilings.MAX_SAMPLES_PER_SEAM:,} (MAX_SAMPLES_PER_SEAM); "
            f"use step >= {smallest_step(seam):.2g} m{hint() if hint else ''}",
        )


def _tooled(robot: Robot, top: Table) -> Robot:
    """The task's robot with its ``[tool]`` (as is when the table is missing or malformed).

    For the millimetre hint of an error raised before the tool is read: a malformed tool is
    reported on its own once the other errors are fixed.
    """
    tool = top.data.get("tool")
    if not isinstance(tool, dict):
        return robot
    try:
        return robot.with_tool(read_tool(Table(tool, top.path, "tool", TaskFileError)))
    except WeldoptError:
        return robot


def _mm_hint(robot: Robot, seam: Seam, R: np.ndarray | None) -> str:
    """The millimetre hint of a seam refused by a ceiling, or ``""``.

    Given when the waypoints look like millimetres typed as metres: every waypoint divided by
    1000 is reachable by the closed form, in the seam's orientation ``R`` (``R_0_tcp``; without
    one, torch angles, an orientation is not known yet and the hint needs the position within
    the outer reach of the wrist centre plus the tool's length).
    """
    from weldopt.core.units import seam_mm_hint
    from weldopt.kinematics.ik_geometry import arm_geometry

    def reachable(p: np.ndarray) -> bool:
        try:
            if R is None:
                geo = arm_geometry(robot.rows)
                d = float(np.linalg.norm(p - (0.0, 0.0, geo.r1)))
                return d <= geo.l1 + geo.l2 + abs(geo.r6) + float(
                    np.linalg.norm(robot.T_6_tcp[:3, 3])
                )
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, p
            robot.ik(T, frame="tcp")
        except WeldoptError:  # Unreachable, or not an OPW arm: no hint
            return False
        return True

    return seam_mm_hint(seam.waypoints, reachable)


def _seam_table(
    seam_t: Table, robot: Callable[[], Robot] | None = None
) -> tuple[Seam, np.ndarray, float, float]:
    """One seam table: geometry, orientation, speed, step (the table is finished).

    ``robot`` gives the robot (with its tool) for the millimetre hint of the sample ceiling.
    """
    seam = _seam(seam_t)
    R = seam_t.array("orientation", (3, 3))
    try:
        check_rotation(R, "orientation")
    except InputError as exc:
        raise seam_t.fail("orientation", str(exc)) from None
    speed = _speed(seam_t)
    step = seam_t.number("step", positive=True)
    _check_sample_count(
        seam_t, seam, step, None if robot is None else lambda: _mm_hint(robot(), seam, R)
    )
    seam_t.finish()
    return seam, R, speed, step


_REQUIRED = object()

BLEND_MAX_TURN = 0.025
"""Largest turn between samples on a blended corner's arc [rad]."""


def _torch_angles(t: Table) -> TorchAngles | None:
    """``work_angle_deg``, ``travel_angle_deg``, ``roll_deg``; ``None`` when neither angle is given."""
    keys = ("work_angle_deg", "travel_angle_deg", "roll_deg")
    if not any(t.has(k) for k in keys):
        return None
    if t.has("orientation"):
        raise t.fail(
            "orientation", "give either 'orientation' or the torch angles (work_angle_deg, ...)"
        )
    vals = {}
    for k in keys[:2]:
        v = t.number(k)
        if abs(v) > MAX_TORCH_ANGLE_DEG:
            raise t.fail(k, f"must be within +-{MAX_TORCH_ANGLE_DEG:g} deg, got {v:g}")
        vals[k] = v
    roll = t.number("roll_deg", default=0.0)
    if abs(roll) > 180.0:
        raise t.fail("roll_deg", f"must be within +-180 deg, got {roll:g}")
    return TorchAngles(
        work=np.radians(vals["work_angle_deg"]),
        travel=np.radians(vals["travel_angle_deg"]),
        roll=np.radians(roll),
    )


_SPEED_KEYS = {"speed": 1.0, "speed_mm_s": 1e-3, "speed_cm_min": 1e-2 / 60.0}


def _speed(t: Table) -> float:
    """The travel speed [m/s] from exactly one of ``speed``, ``speed_mm_s``, ``speed_cm_min``."""
    given = [k for k in _SPEED_KEYS if t.has(k)]
    if len(given) != 1:
        raise t.fail(
            given[1] if len(given) > 1 else "speed",
            "give exactly one of 'speed' [m/s], 'speed_mm_s', 'speed_cm_min'"
            + (f"; got {', '.join(given)}" if given else " (required)"),
        )
    return t.number(given[0], positive=True) * _SPEED_KEYS[given[0]]


def _weave(t: Table | None, speed: float, step: float) -> Weave | None:
    if t is None:
        return None
    d = Weave()
    pattern = t.string("pattern", default=d.pattern, choices=WEAVE_PATTERNS)
    vals = {
        k: t.number(k, positive=True, max_abs=MAX_COORDINATE if k == "amplitude" else None)
        for k in ("amplitude", "frequency")
    }
    dwells = {
        k: t.number(k, default=0.0, nonnegative=True)
        for k in ("dwell_left", "dwell_right", "dwell_center")
    }
    for k, v in dwells.items():
        if v > 0.0 and pattern != "trapezoid":
            raise t.fail(k, f"dwells need pattern = 'trapezoid' (got {pattern!r})")
    try:
        w = Weave(pattern=pattern, **vals, **dwells)
    except InputError as exc:
        raise t.fail("dwell_left", str(exc)) from None
    if step > w.max_step(speed) * (1.0 + 1e-9):
        raise TaskFileError(
            t.path,
            "seam.step",
            f"a step of {step:g} m is too coarse for the weave: its {w.wavelength(speed) * 1e3:.4g} "
            f"mm wavelength (speed / frequency) needs at least 20 samples per period; use step <= "
            f"{np.floor(w.max_step(speed) * 1e7) / 1e7:g} m",
        )
    t.finish()
    return w


def _robot(top: Table, path: Path, loader: Callable[[str | Path], Robot]) -> Robot:
    ref = top.string("robot")
    candidate = (path.parent / ref) if not Path(ref).is_absolute() else Path(ref)
    try:
        return loader(candidate if candidate.suffix or candidate.exists() else ref)
    except RobotFileError as exc:
        raise top.fail("robot", str(exc)) from None


def _seam(t: Table) -> Seam:
    has_points, has_segments = t.has("points"), t.has("segment")
    if has_points == has_segments:
        raise t.fail(
            None, "give either 'points' (a polyline) or 'start' with [[seam.segment]] tables"
        )
    try:
        if has_points:
            raw = t.raw("points")
            if isinstance(raw, list) and len(raw) > ceilings.MAX_WAYPOINTS_PER_SEAM:
                raise t.fail("points", _too_many_waypoints(len(raw)))
            pts = t.array("points", (None, 3), max_abs=MAX_COORDINATE)
            if pts.shape[0] < 2:
                raise t.fail("points", f"a seam needs at least two points, got {pts.shape[0]}")
            for i in range(1, len(pts)):
                if np.linalg.norm(pts[i] - pts[i - 1]) < 1e-6:
                    raise t.fail(f"points[{i}]", "repeats the previous point")
            return Seam.polyline(pts)
        start = t.array("start", (3,), max_abs=MAX_COORDINATE)
        segments: list[Line | Arc] = []
        tables = t.tables("segment")
        if len(tables) + 1 > ceilings.MAX_WAYPOINTS_PER_SEAM:
            raise t.fail("segment", _too_many_waypoints(len(tables) + 1))
        for st in tables:
            kind = st.string("type", choices=("line", "arc"))
            end = st.array("to", (3,), max_abs=MAX_COORDINATE)
            try:
                if kind == "line":
                    segments.append(Line(start, end))
                else:
                    segments.append(Arc(start, st.array("via", (3,), max_abs=MAX_COORDINATE), end))
            except InputError as exc:
                raise st.fail(None, str(exc)) from None
            st.finish()
            start = end
        if not segments:
            raise t.fail("segment", "at least one segment is needed")
        return Seam(tuple(segments))
    except InputError as exc:
        raise t.fail(None, str(exc)) from None


def _too_many_waypoints(n: int) -> str:
    return (
        f"{n:,} waypoints is more than the ceiling of {ceilings.MAX_WAYPOINTS_PER_SEAM:,} "
        "(MAX_WAYPOINTS_PER_SEAM); split the seam, or thin out the points"
    )


def _task_path(path: str | Path) -> Path:
    """The task file ``path`` names: the file itself, else a bundled example of that name."""
    text = str(path)
    found = find_example(text)
    if found is not None:
        return found
    p = Path(text)
    if not p.exists() and text:
        names = ", ".join(bundled_examples()) or "none"
        raise TaskFileError(
            p, None, f"file not found, and not the name of a bundled example (bundled: {names})"
        )
    return p


def _min_duration(length: float, speed: float, timing: TimingOptions) -> float:
    lines = 2.0 * timing.standoff / timing.approach_speed
    rests = (
        timing.dwell_start + timing.dwell_end + timing.preflow + timing.burnback + timing.postflow
    )
    return length / speed + lines + rests


def _check_durations(
    path: Path,
    length: float,
    speed: float,
    timing: TimingOptions,
    top: Table,
    simulation: SimulationOptions,
) -> None:
    """Refuse a ``timing.dt`` or ``simulation.dt`` that asks for too many samples or steps.

    The trajectory lasts at least ``length / speed`` plus the dwells [s] (see
    :attr:`Task.min_duration`); the figures compared with the ceilings are lower bounds, so
    what is refused here would be refused by the stages too, only later.
    """
    weld = length / speed
    lines = 2.0 * timing.standoff / timing.approach_speed
    duration = _min_duration(length, speed, timing)
    limit = ceilings.MAX_TRAJECTORY_SAMPLES
    n = duration / timing.dt
    if n > limit:
        what = (
            f"the trajectory lasts at least {duration:.6g} s (the {length:.6g} m weld at "
            f"{speed:g} m/s takes {weld:.6g} s, the approach and retract lines at "
            f"{timing.approach_speed:g} m/s {lines:.6g} s, the dwells {timing.dwell_start:g} + "
            f"{timing.dwell_end:g} s) and at timing.dt = {timing.dt:g} s would have at least "
            f"{count_text(n)} samples, more than the ceiling of {limit:,} (MAX_TRAJECTORY_SAMPLES)"
        )
        dt_fix = round_up(duration / limit)
        if duration / TimingOptions().dt <= limit:
            raise TaskFileError(path, "timing.dt", f"{what}; use dt >= {dt_fix:g} s")
        parts = {
            "seam.speed": weld,
            "timing.approach_speed": lines,
            "timing.dwell_start": timing.dwell_start,
            "timing.dwell_end": timing.dwell_end,
        }
        field = max(parts, key=lambda k: parts[k])
        fix = {
            "seam.speed": "raise the travel speed",
            "timing.approach_speed": "raise the approach speed",
            "timing.dwell_start": "shorten the start dwell",
            "timing.dwell_end": "shorten the end dwell",
        }[field]
        if dt_fix <= 0.1:
            fix += f", or use timing.dt >= {dt_fix:g} s"
        raise TaskFileError(path, field, f"{what}; {fix}")
    sim_t = top.data.get("simulation")
    if isinstance(sim_t, dict) and "dt" in sim_t:  # the default step is checked by simulate
        steps = ceilings.simulation_steps(duration, simulation.dt)
        if steps > ceilings.MAX_SIMULATION_STEPS:
            raise TaskFileError(
                path,
                "simulation.dt",
                f"simulating the at least {duration:.6g} s long trajectory at dt = "
                f"{simulation.dt:g} s asks for at least {count_text(steps)} steps, more than the ceiling "
                f"of {ceilings.MAX_SIMULATION_STEPS:,} (MAX_SIMULATION_STEPS); use dt >= "
                f"{round_up(duration / (ceilings.MAX_SIMULATION_STEPS - 1)):g} s",
            )


def _unit(t: Table, key: str, default: object = None) -> np.ndarray:
    v = t.array(key, (3,), default=default)
    n = float(np.linalg.norm(v))
    if abs(n - 1.0) > 1e-6:
        raise t.fail(key, f"must be a unit vector, |{key}| = {n:.6g}")
    return v / n


def _motion(t: Table | None) -> PlaneMotion:
    if t is None:
        return PlaneMotion()
    kind = t.string("type", choices=MOTION_KINDS)
    if kind == "constant":
        params: dict[str, float | np.ndarray] = {"value": t.number("value", max_abs=MAX_COORDINATE)}
    elif kind == "ramp":
        params = {
            k: t.number(k, max_abs=MAX_COORDINATE if k in ("start", "end") else None)
            for k in ("start", "end", "t0", "t1")
        }
        if not params["t1"] > params["t0"]:
            raise t.fail("t1", f"must be > t0 ({params['t0']:g}), got {params['t1']:g}")
    elif kind == "sine":
        params = {
            "mean": t.number("mean", default=0.0, max_abs=MAX_COORDINATE),
            "amplitude": t.number("amplitude", max_abs=MAX_COORDINATE),
            "frequency": t.number("frequency", positive=True),
            "phase": t.number("phase", default=0.0, angle=True),
        }
    else:
        pts = t.array("points", (None, 2))
        if pts.shape[0] < 2:
            raise t.fail("points", "a table needs at least two (t, offset) points")
        if np.any(np.abs(pts[:, 1]) > MAX_COORDINATE):
            raise t.fail("points", f"offsets must be at most {MAX_COORDINATE:g} m in magnitude")
        if np.any(np.diff(pts[:, 0]) <= 0):
            raise t.fail("points", "times must be strictly increasing")
        params = {"points": pts}
    t.finish()
    return PlaneMotion(kind, params)


def _workpiece(t: Table | None, seam: Seam, R: np.ndarray) -> Workpiece:
    default_point = seam.waypoints[0]
    default_normal = -R[:, 2]  # the plate faces the torch: normal against the torch axis
    if t is None:
        return Workpiece(point=default_point, normal=default_normal)
    wp = Workpiece(
        point=t.array("point", (3,), default=default_point, max_abs=MAX_COORDINATE),
        normal=_unit(t, "normal", default=default_normal),
        size=t.array("size", (2,), default=[0.6, 0.4], max_abs=MAX_COORDINATE),
        thickness=t.number("thickness", default=0.01, positive=True, max_abs=MAX_COORDINATE),
        motion=_motion(t.sub("motion", default=None)),
    )
    if np.any(wp.size <= 0):
        raise t.fail("size", "width and height must be > 0")
    t.finish()
    return wp


def _optimize(t: Table | None) -> OptimizeOptions:
    if t is None:
        return OptimizeOptions()
    d = OptimizeOptions()
    branch = t.string("branch", default=d.branch)
    if branch != "auto":
        from weldopt.kinematics.ik_closed_form import BRANCHES

        if branch not in BRANCHES:
            raise t.fail(
                "branch",
                f"must be 'auto' or one of {', '.join(map(repr, BRANCHES))}; got {branch!r}",
            )
    max_iter = t.raw("max_iter", default=d.max_iter)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise t.fail("max_iter", f"must be a positive integer, got {max_iter!r}")
    if max_iter > ceilings.MAX_SOLVER_ITERATIONS:
        raise t.fail(
            "max_iter",
            f"{max_iter:,} is more than the ceiling of {ceilings.MAX_SOLVER_ITERATIONS:,} "
            "(MAX_SOLVER_ITERATIONS); the seam NLP converges in tens of iterations",
        )
    o = OptimizeOptions(
        orientation=t.string("orientation", default=d.orientation, choices=ORIENTATION_MODES),
        branch=branch,
        smoothness_weight=t.number(
            "smoothness_weight", default=d.smoothness_weight, nonnegative=True
        ),
        seed_weight=t.number("seed_weight", default=d.seed_weight, nonnegative=True),
        work_angle_window_deg=t.number("work_angle_window_deg", default=0.0, nonnegative=True),
        travel_angle_window_deg=t.number("travel_angle_window_deg", default=0.0, nonnegative=True),
        tol=t.number("tol", default=d.tol, positive=True),
        max_iter=max_iter,
        position_tol=t.number("position_tol", default=d.position_tol, positive=True),
        orientation_tol=t.number("orientation_tol", default=d.orientation_tol, positive=True),
    )
    if o.orientation == "fixed" and (o.work_angle_window_deg or o.travel_angle_window_deg):
        raise t.fail("orientation", "torch-angle windows need orientation = 'tool_axis'")
    if max(o.work_angle_window_deg, o.travel_angle_window_deg) >= 45.0:
        raise t.fail("work_angle_window_deg", "angle windows must be below 45 degrees")
    t.finish()
    return o


def _timing(t: Table | None, robot: Robot, process: Table | None = None) -> TimingOptions:
    if t is None and process is None:
        return TimingOptions()
    if t is None:
        t = Table({}, process.path if process else None, "timing", TaskFileError)
    d = TimingOptions()
    home = t.array("home", (6,), default=None)
    if home is not None and not robot.limits.within_position(home):
        raise t.fail("home", "outside the robot's joint position limits")
    o = TimingOptions(
        dt=t.number("dt", default=d.dt, positive=True),
        standoff=t.number("standoff", default=d.standoff, positive=True, max_abs=MAX_COORDINATE),
        approach_speed=t.number("approach_speed", default=d.approach_speed, positive=True),
        dwell_start=_alias(t, "dwell_start", process, "ignition"),
        dwell_end=_alias(t, "dwell_end", process, "crater_fill"),
        corners=t.string("corners", default=d.corners, choices=("stop", "blend")),
        home=home,
        air_speed_scale=t.number("air_speed_scale", default=d.air_speed_scale, positive=True),
        blend_radius=t.number("blend_radius", default=None, positive=True, max_abs=MAX_COORDINATE),
        **{
            k: (process.number(k, default=0.0, nonnegative=True) if process else 0.0)
            for k in ("preflow", "burnback", "postflow")
        },
    )
    if o.dt > 0.1:
        raise t.fail("dt", f"must be at most 0.1 s, got {o.dt:g}")
    if o.air_speed_scale > 1.0:
        raise t.fail("air_speed_scale", f"must be in (0, 1], got {o.air_speed_scale:g}")
    if o.corners == "blend" and o.blend_radius is None:
        raise t.fail("blend_radius", 'corners = "blend" needs blend_radius [m]')
    if o.corners != "blend" and o.blend_radius is not None:
        raise t.fail("blend_radius", 'blend_radius needs corners = "blend"')
    t.finish()
    if process is not None:
        process.finish()
    return o


def _alias(t: Table, old: str, process: Table | None, new: str) -> float:
    """``[timing] old`` or its ``[process] new`` alias (>= 0 [s]; both given is an error)."""
    if process is not None and process.has(new):
        if t.has(old):
            raise process.fail(new, f"give either [process].{new} or its alias [timing].{old}")
        return process.number(new, nonnegative=True)
    return t.number(old, default=0.0, nonnegative=True)


def _contact(t: Table | None) -> ContactParams | None:
    if t is None:
        return None
    d = ContactParams()
    o = ContactParams(
        law=t.string("law", default=d.law, choices=CONTACT_LAWS),
        k=t.number("k", default=d.k, positive=True),
        b=t.number("b", default=d.b, nonnegative=True),
        exponent=t.number("exponent", default=d.exponent, positive=True),
        x_full=t.number("x_full", default=d.x_full, positive=True),
    )
    t.finish()
    return o


def _simulation(t: Table | None) -> SimulationOptions:
    if t is None:
        return SimulationOptions()
    d = SimulationOptions()

    def gains(key: str, default: np.ndarray) -> np.ndarray:
        raw = t.raw(key, default=None)
        if raw is None:
            return default
        g = np.full(6, t.number(key)) if isinstance(raw, (int, float)) else t.array(key, (6,))
        if np.any(g <= 0):
            raise t.fail(key, "gains must be > 0")
        return g

    o = SimulationOptions(
        dt=t.number("dt", default=d.dt, positive=True),
        integrator=t.string("integrator", default=d.integrator, choices=("semi-implicit-euler",)),
        kp=gains("kp", d.kp),
        kd=gains("kd", d.kd),
    )
    t.finish()
    return o


def _export(t: Table | None) -> ExportOptions:
    if t is None:
        return ExportOptions()
    d = ExportOptions()

    def integer(key: str, default: int, hi: int) -> int:
        v = t.raw(key, default=default)
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= hi:
            raise t.fail(key, f"must be an integer in [1, {hi}], got {v!r}")
        return v

    def signal(key: str, default: str) -> str:
        s = t.string(key, default=default)
        if not s.isidentifier() or not s.isascii() or len(s) > 32:
            raise t.fail(key, f"must be a RAPID identifier (letters, digits, _), got {s!r}")
        return s

    zone = t.raw("zone_mm", default=None)
    o = ExportOptions(
        arc_output=integer("arc_output", d.arc_output, 8192),
        arc_signal=signal("arc_signal", d.arc_signal),
        gas_output=integer("gas_output", d.gas_output, 8192),
        gas_signal=signal("gas_signal", d.gas_signal),
        air_cptp_percent=t.number(
            "air_cptp_percent", default=d.air_cptp_percent, nonnegative=True, max_abs=100.0
        ),
        air_zone_mm=t.number(
            "air_zone_mm", default=d.air_zone_mm, nonnegative=True, max_abs=1000.0
        ),
        tool_number=integer("tool_number", d.tool_number, 16),
        base_number=integer("base_number", d.base_number, 32),
        zone_mm=None if zone is None else t.number("zone_mm", positive=True, max_abs=1000.0),
        ptp_velocity_percent=t.number(
            "ptp_velocity_percent", default=d.ptp_velocity_percent, positive=True, max_abs=100.0
        ),
        air_speed_mm_s=t.number(
            "air_speed_mm_s", default=d.air_speed_mm_s, positive=True, max_abs=10000.0
        ),
        tool_mass_kg=t.number(
            "tool_mass_kg", default=d.tool_mass_kg, positive=True, max_abs=1000.0
        ),
    )
    if o.gas_output == o.arc_output:
        raise t.fail("gas_output", f"must differ from arc_output ({o.arc_output})")
    if o.gas_signal == o.arc_signal:
        raise t.fail("gas_signal", f"must differ from arc_signal ({o.arc_signal!r})")
    t.finish()
    return o
