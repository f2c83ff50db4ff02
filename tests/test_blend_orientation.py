"""Issue 23, item 1: a blended corner's orientation turns over its own window, jerk-continuous.

Measured from ``trajectory.csv`` (read with :mod:`csv`) by a forward kinematics written here
from the robot file's MDH rows (read with :mod:`tomllib`), and against the L's geometry written
here: the TCP speed through the blend, the torch's angular rate (continuous, no step at the
arc's ends), the work and travel angles (nominal outside the window, reported inside).
"""

from __future__ import annotations

import numpy as np
import pytest
from tests._fk import mdh_fk, read, tool

from weldopt.errors import TaskFileError
from weldopt.runs.plan import run_plan
from weldopt.taskfile import load_task

L_COURSE = """robot = "simsys6"
[seam]
points = [[0.55, -0.15, 0.0], [0.55, 0.1, 0.0], [0.55, 0.1, 0.2]]
work_angle_deg = 0.0
travel_angle_deg = 0.0
speed = 0.008
step = 0.002
corners = "blend"
blend_radius = 0.005
[workpiece]
point = [0.55, 0.0, 0.1]
normal = [-1.0, 0.0, 0.0]
"""

L_KR10 = """robot = "kuka_kr10r1420"
[seam]
points = [[0.85, -0.15, 0.45], [0.85, 0.1, 0.45], [0.7, 0.1, 0.45]]
work_angle_deg = 40.0
travel_angle_deg = 10.0
speed_cm_min = 40.0
step = 0.002
corners = "blend"
blend_radius = {r}
[tool]
translation = [0.131, 0.0, 0.325]
euler_zyx_deg = [0.0, 22, 0.0]
[workpiece]
point = [0.85, 0.0, 0.45]
normal = [0.0, 0.0, 1.0]
size = [0.4, 0.5]
"""


def _plan(tmp_path_factory, name: str, text: str):
    d = tmp_path_factory.mktemp(name)
    (d / "task.toml").write_text(text)
    task = load_task(d / "task.toml")
    out = run_plan(task, d / "plan")
    return task, out, read(d / "plan")


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    return _plan(tmp_path_factory, "course", L_COURSE)


@pytest.fixture(scope="module", params=[0.04, 0.01])
def kr10(request, tmp_path_factory):
    return request.param, _plan(tmp_path_factory, "kr10", L_KR10.format(r=request.param))


def _steady(tr, T, cut: float):
    """Arc-on rows farther than ``cut`` [m] of travel from the weld's ends, and their poses."""
    rows = np.flatnonzero(tr["arc"])
    P = T[rows, :3, 3]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    keep = (s > cut) & (s < s[-1] - cut)
    return rows[keep]


def _angular_rate(R: np.ndarray, dt: float) -> np.ndarray:
    """``(K-1, 3)`` the angular velocity between successive rotations (world axes) [rad/s]."""
    D = np.einsum("kij,kjl->kil", R[1:], np.transpose(R[:-1], (0, 2, 1)))  # R_{k+1} R_k^T
    ang = np.arccos(np.clip((np.trace(D, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    w = np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0], D[:, 1, 0] - D[:, 0, 1]], 1)
    n = np.linalg.norm(w, axis=1)
    scale = np.where(n > 1e-15, ang / np.maximum(n, 1e-300), 0.5)
    return w * scale[:, None] / dt


def _check_blend(tr, T, speed: float, corner_window: tuple[np.ndarray, float]) -> None:
    dt = tr["t"][1] - tr["t"][0]
    rows = _steady(tr, T, cut=0.02)
    assert np.all(np.diff(rows) == 1)  # one piece: the torch never stops at the corner
    P = T[rows, :3, 3]
    v = np.linalg.norm(np.diff(P, axis=0), axis=1) / dt
    assert np.max(np.abs(v - speed)) / speed < 0.005
    w = _angular_rate(T[rows, :3, :3], dt)
    assert np.linalg.norm(w, axis=1).max() > 0.02  # the torch does turn at the corner
    jump = np.linalg.norm(np.diff(w, axis=0), axis=1)
    # continuous: no step at the arc's ends; the rate changes by a small part of its peak a sample
    assert jump.max() < 0.02 * np.linalg.norm(w, axis=1).max()
    corner, half = corner_window
    near = np.linalg.norm(P - corner, axis=1) < half + 0.01  # the window, within 10 mm
    assert near.any() and (~near).any()


def test_a_5_mm_blend_plans_at_8_mm_s_on_the_course_arm(course):
    task, out, tr = course
    T = mdh_fk("simsys6", tr["q"], np.eye(4))
    _check_blend(tr, T, 0.008, (np.array([0.55, 0.1, 0.0]), 0.05))
    rows = _steady(tr, T, 0.02)
    a = T[rows, :3, 2]  # work and travel angle 0: the torch axis stays along -normal
    assert np.degrees(np.arccos(np.clip(a @ [1.0, 0.0, 0.0], -1, 1))).max() < 0.05
    assert out.verification.ok and out.result.seams[0].weld.ok


def _angles(T: np.ndarray, tangent: np.ndarray, n: np.ndarray):
    a = T[:, :3, 2]
    b = np.cross(n, tangent)
    down = -(a @ n)
    work = np.degrees(np.arctan2(np.einsum("ij,ij->i", a, b), down))
    travel = np.degrees(np.arctan2(np.einsum("ij,ij->i", a, tangent), down))
    return work, travel


def test_blends_with_the_400_mm_torch_plan_at_40_cm_min_on_the_kr10(kr10):
    radius, (task, out, tr) = kr10
    T = mdh_fk("kuka_kr10r1420", tr["q"], tool([0.131, 0.0, 0.325], 22.0))
    corner = np.array([0.85, 0.1, 0.45])
    _check_blend(tr, T, 0.4 / 60.0, (corner, 0.05))
    assert out.verification.ok and out.result.seams[0].weld.ok
    # the angles: nominal outside the orientation window (50 mm of travel each side of the
    # arc's midpoint, measured here as distance from the corner's bisector point)
    rows = _steady(tr, T, 0.02)
    P = T[rows, :3, 3]
    first = P[:, 1] < 0.1 - radius - 0.05 - 1e-3  # on the first leg, before the window
    second = P[:, 0] < 0.85 - radius - 0.05 - 1e-3  # on the second leg, after it
    n = np.array([0.0, 0.0, 1.0])
    for m, t in ((first, [0.0, 1.0, 0.0]), (second, [-1.0, 0.0, 0.0])):
        assert m.sum() > 100
        work, travel = _angles(T[rows[m]], np.tile(t, (m.sum(), 1)), n)
        assert np.max(np.abs(work - 40.0)) < 0.05 and np.max(np.abs(travel - 10.0)) < 0.05
    rep = out.report["seams"][0]["weld"]["window_angles_deg"]
    assert rep is not None and rep["work"][0] < 40.0 + 1e-9 and rep["work"][1] > 40.0 - 1e-9


def test_orientation_zone_key_and_its_range(tmp_path):
    p = tmp_path / "t.toml"
    p.write_text(L_COURSE.replace('corners = "blend"', 'corners = "blend"\norientation_zone = 0.02'))
    task = load_task(p)
    (w,) = task.first.orientation_windows
    assert w.s1 - w.s0 == pytest.approx(0.04)
    p.write_text(L_COURSE.replace('corners = "blend"', 'corners = "blend"\norientation_zone = 2.0'))
    with pytest.raises(TaskFileError, match="orientation_zone"):
        load_task(p)
