"""Issue 13, task files and plans: every new key, every error, the bundled examples.

The plans' figures are measured here from the trajectory's samples with Pinocchio's FK (via
``Robot.fk``) and simple geometry of the examples' straight seams, not by the weld checks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from weldopt.errors import Infeasible, TaskFileError
from weldopt.runs.plan import plan_task, run_plan
from weldopt.taskfile import load_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HEAD = 'robot = "simsys6"\n'
SEAM = "[seam]\npoints = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]\nstep = 0.002\n"
WP = "[workpiece]\nnormal = [-1.0, 0.0, 0.0]\n"
MATRIX = "orientation = [[0,0,1],[1,0,0],[0,1,0]]\n"
ANGLES = "work_angle_deg = 20.0\ntravel_angle_deg = 12.0\n"


def _load(tmp_path: Path, text: str):
    p = tmp_path / "task.toml"
    p.write_text(HEAD + text)
    return load_task(p)


def _fails(tmp_path: Path, text: str, field: str, match: str) -> None:
    with pytest.raises(TaskFileError, match=match) as ei:
        _load(tmp_path, text)
    assert ei.value.field == field, ei.value


# ----------------------------------------------------------------------------- keys
def test_angles_replace_the_matrix_and_need_the_plate_normal(tmp_path):
    task = _load(tmp_path, SEAM + ANGLES + "roll_deg = 15.0\nspeed = 0.008\n" + WP)
    assert task.torch is not None
    assert math.degrees(task.torch.work) == pytest.approx(20.0)
    smp = task.samples()
    a, t, n = smp.R[0][:, 2], np.array([0, 1.0, 0]), np.array([-1.0, 0, 0])
    b = np.cross(n, t)
    assert math.degrees(math.atan2(a @ b, -(a @ n))) == pytest.approx(20.0, abs=1e-12)
    assert math.degrees(math.atan2(a @ t, -(a @ n))) == pytest.approx(12.0, abs=1e-12)
    np.testing.assert_allclose(task.orientation, smp.R[0], atol=1e-15)
    _fails(tmp_path, SEAM + ANGLES + "speed = 0.008\n", "seam.work_angle_deg", "normal")
    _fails(tmp_path, SEAM + ANGLES + MATRIX + "speed = 0.008\n" + WP, "seam.orientation", "either")
    _fails(
        tmp_path,
        SEAM + "work_angle_deg = 85.0\ntravel_angle_deg = 0.0\nspeed = 0.008\n" + WP,
        "seam.work_angle_deg",
        "80",
    )
    _fails(
        tmp_path,
        SEAM + "work_angle_deg = 5.0\nspeed = 0.008\n" + WP,
        "seam.travel_angle_deg",
        "missing",
    )
    _fails(
        tmp_path, SEAM + ANGLES + "roll_deg = 200.0\nspeed = 0.008\n" + WP, "seam.roll_deg", "180"
    )


@pytest.mark.parametrize(
    ("key", "value", "m_s"), [("speed_mm_s", 8.0, 0.008), ("speed_cm_min", 48.0, 0.008)]
)
def test_speeds_as_welders_write_them(tmp_path, key, value, m_s):
    task = _load(tmp_path, SEAM + MATRIX + f"{key} = {value}\n")
    assert task.speed == pytest.approx(m_s, rel=1e-15)


def test_exactly_one_speed_key(tmp_path):
    _fails(
        tmp_path,
        SEAM + MATRIX + "speed = 0.008\nspeed_mm_s = 8.0\n",
        "seam.speed_mm_s",
        "exactly one",
    )
    _fails(tmp_path, SEAM + MATRIX, "seam.speed", "exactly one")
    _fails(tmp_path, SEAM + MATRIX + "speed_cm_min = -1.0\n", "seam.speed_cm_min", "> 0")


def test_process_keys_and_their_aliases(tmp_path):
    proc = "[process]\npreflow = 0.3\nignition = 0.2\ncrater_fill = 0.5\nburnback = 0.05\npostflow = 0.5\n"
    task = _load(tmp_path, SEAM + MATRIX + "speed = 0.01\n" + proc)
    o = task.timing
    assert (o.preflow, o.dwell_start, o.dwell_end, o.burnback, o.postflow) == (
        0.3,
        0.2,
        0.5,
        0.05,
        0.5,
    )
    _fails(
        tmp_path,
        SEAM + MATRIX + "speed = 0.01\n[timing]\ndwell_start = 0.1\n[process]\nignition = 0.2\n",
        "process.ignition",
        "alias",
    )
    _fails(
        tmp_path,
        SEAM + MATRIX + "speed = 0.01\n[timing]\ndwell_end = 0.1\n[process]\ncrater_fill = 0.2\n",
        "process.crater_fill",
        "alias",
    )
    _fails(
        tmp_path,
        SEAM + MATRIX + "speed = 0.01\n[process]\npreflow = -0.1\n",
        "process.preflow",
        ">= 0",
    )
    _fails(
        tmp_path,
        SEAM + MATRIX + "speed = 0.01\n[process]\npre_flow = 0.1\n",
        "process.pre_flow",
        "unknown",
    )


@pytest.mark.parametrize("bad", ["0.0", "1.5", "-0.2"])
def test_air_speed_scale_bounds(tmp_path, bad):
    _fails(
        tmp_path,
        SEAM + MATRIX + f"speed = 0.01\n[timing]\nair_speed_scale = {bad}\n",
        "timing.air_speed_scale",
        "must be",
    )


def test_blend_keys(tmp_path):
    L = "[seam]\npoints = [[0.6, -0.2, 0.0], [0.6, 0.1, 0.0], [0.6, 0.1, 0.2]]\nstep = 0.002\n"
    task = _load(
        tmp_path, L + MATRIX + 'speed = 0.008\n[timing]\ncorners = "blend"\nblend_radius = 0.02\n'
    )
    assert len(task.blends) == 1 and len(task.seam.segments) == 3
    np.testing.assert_array_equal(
        task.polyline, [[0.6, -0.2, 0.0], [0.6, 0.1, 0.0], [0.6, 0.1, 0.2]]
    )
    _fails(
        tmp_path,
        L + MATRIX + 'speed = 0.008\n[timing]\ncorners = "blend"\n',
        "timing.blend_radius",
        "needs",
    )
    _fails(
        tmp_path,
        L + MATRIX + "speed = 0.008\n[timing]\nblend_radius = 0.01\n",
        "timing.blend_radius",
        "needs",
    )
    _fails(
        tmp_path,
        L + MATRIX + 'speed = 0.008\n[timing]\ncorners = "blend"\nblend_radius = 0.5\n',
        "timing.blend_radius",
        r"waypoint 1 .*largest radius",
    )
    _fails(
        tmp_path,
        L + MATRIX + 'speed = 0.008\n[timing]\ncorners = "round"\n',
        "timing.corners",
        "blend",
    )


def test_weave_keys_and_errors(tmp_path):
    base = "[seam]\npoints = [[0.6, -0.1, 0.1], [0.6, 0.1, 0.1]]\n" + ANGLES + "speed_mm_s = 6.0\n"
    weave = '[seam.weave]\npattern = "sine"\namplitude = 0.002\nfrequency = 1.5\n'
    task = _load(tmp_path, base + "step = 0.0002\n" + weave + WP)
    assert task.weave is not None and task.weave.frequency == 1.5
    _fails(tmp_path, base + "step = 0.001\n" + weave + WP, "seam.step", r"step <= 0\.0002 m")
    bad = {
        'pattern = "square"': ("seam.weave.pattern", "one of"),
        "amplitude = 0.0": ("seam.weave.amplitude", "> 0"),
        "frequency = 0.0": ("seam.weave.frequency", "> 0"),
        "dwell_left = 0.1": ("seam.weave.dwell_left", "trapezoid"),
        "wobble = 1": ("seam.weave.wobble", "unknown"),
    }
    for line, (field, match) in bad.items():
        key = line.split(" =")[0]
        w = "\n".join(x for x in weave.splitlines() if not x.startswith(key)) + "\n" + line + "\n"
        _fails(tmp_path, base + "step = 0.0002\n" + w + WP, field, match)
    trap = '[seam.weave]\npattern = "trapezoid"\namplitude = 0.002\nfrequency = 1.5\ndwell_left = 0.4\ndwell_right = 0.4\n'
    _fails(tmp_path, base + "step = 0.0002\n" + trap + WP, "seam.weave.dwell_left", "no time")


# ----------------------------------------------------------------------------- plans
def _fk(task, traj):
    return task.robot.fk(traj.q, task.frame)


def test_fillet_example_holds_its_angles_on_the_seam():
    task = load_task(EXAMPLES / "seam_fillet_angles.toml")
    out = plan_task(task)
    assert out.report["status"] == "ok" and out.verification.ok
    tr = out.timed.trajectory
    T = _fk(task, tr)[tr.arc_on]
    a, t, n = T[:, :3, 2], np.array([0, 1.0, 0]), np.array([-1.0, 0, 0])
    b = np.cross(n, t)
    work = np.degrees(np.arctan2(a @ b, -(a @ n)))
    travel = np.degrees(np.arctan2(a @ t, -(a @ n)))
    assert np.max(np.abs(work - 30.0)) < 0.05 and np.max(np.abs(travel - 10.0)) < 0.05
    assert out.report["weld"]["violations"] == []


def test_woven_example_measured_from_fk_of_the_samples():
    task = load_task(EXAMPLES / "seam_weave.toml")
    out = plan_task(task)
    assert (
        out.report["status"] == "ok"
        and out.verification.ok
        and not out.report["weld"]["violations"]
    )
    tr = out.timed.trajectory
    P = _fk(task, tr)[:, :3, 3]
    ((t0, t1),) = out.timed.cruise_windows
    m = (tr.t >= t0) & (tr.t <= t1)
    lat = -(P[m, 2] - 0.1)  # b = n x t = -z0 on this seam
    assert 0.5 * (lat.max() - lat.min()) == pytest.approx(0.002, rel=0.03)
    tt = tr.t[m]
    up = np.flatnonzero((lat[:-1] < 0) & (lat[1:] >= 0))
    freq = (len(up) - 1) / (tt[up[-1]] - tt[up[0]])
    assert freq == pytest.approx(1.5, rel=0.03)
    v = np.gradient(P[m, 1], tt)  # the progress along y0
    assert np.max(np.abs(v[2:-2] - 0.006)) / 0.006 < 0.005
    np.testing.assert_allclose(P[m, 0], 0.6, atol=1e-6)  # the weave stays in the plate


def test_blended_l_example_keeps_the_speed_through_the_corner_within_the_radius():
    task = load_task(EXAMPLES / "seam_l_blend.toml")
    out = plan_task(task)
    assert (
        out.report["status"] == "ok"
        and out.verification.ok
        and not out.report["weld"]["violations"]
    )
    tr = out.timed.trajectory
    assert len(out.timed.cruise_windows) == 1  # one piece: no stop at the corner
    P = _fk(task, tr)[:, :3, 3]
    ((t0, t1),) = out.timed.cruise_windows
    m = (tr.t >= t0) & (tr.t <= t1)
    v = np.linalg.norm(np.diff(P[m], axis=0), axis=1) / tr.dt
    assert np.max(np.abs(v - 0.008)) / 0.008 < 0.005
    from weldopt.core.blend import polyline_distance  # brute-force distance to the polyline

    d = polyline_distance(P[tr.arc_on], np.array(task.polyline))
    assert 0.0 < d.max() <= 0.04


def test_process_example_timeline_gas_and_arc(tmp_path):
    task = load_task(EXAMPLES / "seam_process.toml")
    out = run_plan(task, tmp_path / "plan")
    tr = out.timed.trajectory
    dt = tr.dt
    gas, arc = tr.gas_on, tr.arc_on
    assert np.all(gas[arc])  # no arc without gas
    first_gas, first_arc = np.flatnonzero(gas)[0], np.flatnonzero(arc)[0]
    assert (first_arc - first_gas) * dt == pytest.approx(0.3, abs=dt)  # preflow
    last_gas, last_arc = np.flatnonzero(gas)[-1], np.flatnonzero(arc)[-1]
    assert (last_gas - last_arc) * dt == pytest.approx(0.55, abs=2 * dt)  # burnback + postflow
    # at rest during the gas-only parts
    assert np.all(np.abs(tr.qd[first_gas:first_arc]) == 0.0)
    events = [e["event"] for e in out.report["timing"]["events"]]
    assert events == ["gas_on", "arc_on", "travel_start", "travel_end", "arc_off", "gas_off"]
    header = (tmp_path / "plan" / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[-3:] == ["phase", "arc_on", "gas_on"]
    from weldopt.core.trajectory import Trajectory

    back = Trajectory.read_csv(tmp_path / "plan" / "trajectory.csv")
    np.testing.assert_array_equal(back.gas_on, gas)


def test_air_speed_scale_slows_the_air_moves_and_leaves_the_weld_unchanged(tmp_path):
    base = HEAD + SEAM + MATRIX + "speed = 0.01\n[timing]\n"
    runs = {}
    for x in (1.0, 0.5):
        p = tmp_path / f"t{x}.toml"
        p.write_text(base + f"air_speed_scale = {x}\n")
        runs[x] = plan_task(load_task(p)).timed
    d_fast, d_slow = (
        next(sg.duration for sg in runs[x].segments if sg.name == "move to stand-off")
        for x in (1.0, 0.5)
    )
    # v, a, j all halved: at least 2^(1/3) longer (the jerk-limited part), at most 2 times
    assert 2 ** (1 / 3) - 1e-3 < d_slow / d_fast < 2.0 + 0.01
    tr1, tr2 = runs[1.0].trajectory, runs[0.5].trajectory
    q1, q2 = tr1.q[tr1.arc_on], tr2.q[tr2.arc_on]
    assert q1.shape == q2.shape
    np.testing.assert_allclose(q2, q1, atol=1e-12)
    np.testing.assert_allclose(tr2.qd[tr2.arc_on], tr1.qd[tr1.arc_on], atol=1e-12)
    peak = np.max(np.abs(tr2.qd[tr2.phase == "approach"]) / load_task(p).robot.limits.velocity)
    assert peak <= 0.5 * (1 + 1e-9)


def test_infeasible_weave_names_the_joint_and_the_highest_frequency(tmp_path):
    text = HEAD + (
        "[seam]\npoints = [[0.6, -0.02, 0.1], [0.6, 0.02, 0.1]]\n" + ANGLES + "speed_mm_s = 6.0\n"
        "step = 0.00002\n[seam.weave]\namplitude = 0.002\nfrequency = 12.0\n" + WP
    )
    p = tmp_path / "w.toml"
    p.write_text(text)
    with pytest.raises(
        Infeasible, match=r"beyond what q\d can follow.*highest feasible frequency"
    ) as ei:
        plan_task(load_task(p))
    assert ei.value.joint is not None and 0.0 < ei.value.feasible < 12.0
