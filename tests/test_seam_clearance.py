"""Clearance on the seam in tool_axis mode: coal distance gradients, and the constrained NLP."""

from __future__ import annotations

from pathlib import Path
from unittest.mock import ANY

import numpy as np
import pytest
import tomllib

from weldopt.core.seam import discretize
from weldopt.errors import WeldoptError
from weldopt.kinematics.mdh import fk_mdh_frames
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.seam.clearance import SeamClearance
from weldopt.planning.seam.plan import plan_seam
from weldopt.runs.plan import plan_task
from weldopt.taskfile import load_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"

CLAMP = """
[[obstacle]]
name = "clamp"
type = "box"
center = [0.725, 0.0, {z}]
size = [0.05, 0.4, 0.02]
"""
"""A clamp under the lower seam's torch: at ``z = -0.026`` its top reaches 4 mm into the torch at
the nominal orientation; in tool_axis mode the unconstrained solution still touches it."""


def _task_text(z: float, window_deg: float | None) -> str:
    text = EXAMPLE.read_text().replace("[[seam]]", CLAMP.format(z=z) + "\n[[seam]]", 1)
    if window_deg is not None:
        text = text.replace(
            "[sequence]",
            f'[optimize]\norientation = "tool_axis"\nwork_angle_window_deg = {window_deg}\n'
            f"travel_angle_window_deg = {window_deg}\n\n[sequence]",
        )
    return text


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "job.toml"
    p.write_text(text)
    return p


def test_distance_gradients_match_finite_differences(tmp_path: Path) -> None:
    task = load_task(_write(tmp_path, _task_text(-0.026, 20.0)))
    assert task.job is not None
    model = build_collision_model(task.robot, task.job.cell)
    rng = np.random.default_rng(7)
    home = np.asarray(task.robot.home)
    qs = home + rng.uniform(-0.6, 0.6, (12, 6))
    d, G = model.distance_gradients(qs)
    np.testing.assert_allclose(d, model.distances(qs), atol=1e-12)
    checked = 0
    for q, g in zip(qs, G, strict=True):
        fd = {}
        for h in (1e-5, 2e-6):
            cols = []
            for j in range(6):
                e = np.zeros(6)
                e[j] = h
                cols.append((model.distances(q + e)[0] - model.distances(q - e)[0]) / (2 * h))
            fd[h] = np.column_stack(cols)
        smooth = np.abs(fd[1e-5] - fd[2e-6]).max(axis=1) < 1e-5  # witness points unique there
        np.testing.assert_allclose(g[smooth], fd[2e-6][smooth], atol=2e-5)
        checked += int(smooth.sum())
    assert checked > 0.9 * G.shape[0] * G.shape[1]


def _segment_box_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray, half: np.ndarray) -> float:
    """Distance from segment a-b to an axis-aligned box, by dense sampling (not coal)."""
    u = np.linspace(0.0, 1.0, 2000)[:, None]
    p = a + u * (b - a)
    d = np.abs(p - c) - half
    out = np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    return float(out.min()) - np.linalg.norm(b - a) / 1999 / 2


def _torch_to_clamp(task, q: np.ndarray, z: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Per sample: the straight 0.2 m torch capsule's distance to the clamp box [m]."""
    T = fk_mdh_frames(task.robot.rows, q)[5] @ task.robot.T_6_tcp
    tip, axis = T[:, :3, 3], T[:, :3, 2]
    c, half = np.array([0.725, 0.0, z]), np.array([0.025, 0.2, 0.01])
    return np.array(
        [
            _segment_box_distance(tip[k] - 0.2 * axis[k], tip[k] - 0.035 * axis[k], c, half) - 0.02
            for k in range(len(q))
        ]
    )


Z_CLEARABLE = -0.026


def test_tool_axis_seam_turns_away_from_a_clamp(tmp_path: Path) -> None:
    task = load_task(_write(tmp_path, _task_text(Z_CLEARABLE, 20.0)))
    assert task.job is not None
    js = task.job.seams[0]
    model = build_collision_model(task.robot, task.job.cell)
    samples = discretize(js.seam, js.orientation, js.step)
    kw = dict(speed=js.speed, workpiece=task.workpiece, seam=js.seam, home=task.timing.home)
    free = plan_seam(task.robot, samples, task.optimize, **kw)  # type: ignore[arg-type]
    clearance = SeamClearance(model, task.timing.standoff)
    kept = plan_seam(task.robot, samples, task.optimize, clearance=clearance, **kw)  # type: ignore[arg-type]
    margin = task.job.cell.margin
    # without the clearance rows the torch tilts into the clamp; with them it keeps the margin,
    # measured here by sampling the torch segment against the box, not by coal
    assert _torch_to_clamp(task, free.path.q, Z_CLEARABLE).min() < 0.0
    assert _torch_to_clamp(task, kept.path.q, Z_CLEARABLE).min() >= margin - 1e-4
    assert kept.path.extras["clearance_rounds"] >= 1
    assert kept.path.ok and kept.path.max_position_error_m <= task.optimize.position_tol


def test_fixed_orientation_seam_over_the_clamp_is_refused(tmp_path: Path) -> None:
    with pytest.raises(WeldoptError) as err:
        plan_task(load_task(_write(tmp_path, _task_text(Z_CLEARABLE, None))))
    msg = str(err.value)
    assert "collision" in msg and "'clamp'" in msg and "'lower'" in msg and "sample" in msg


def test_windows_too_narrow_to_clear_are_refused_saying_so(tmp_path: Path) -> None:
    with pytest.raises(WeldoptError) as err:
        plan_task(load_task(_write(tmp_path, _task_text(-0.022, 3.0))))
    msg = str(err.value)
    assert "collision" in msg and "'clamp'" in msg and "'lower'" in msg
    assert "work/travel angle windows (±3°, ±3°)" in msg


@pytest.mark.slow
def test_tool_axis_job_over_the_clamp_plans_and_its_trajectory_clears_it(tmp_path: Path) -> None:
    from weldopt.core.trajectory import Trajectory
    from weldopt.runs.plan import run_plan

    bundled = EXAMPLE.with_name("job_clamp.toml")  # the example is this task
    generated = tomllib.loads(_task_text(Z_CLEARABLE, 15.0))
    assert tomllib.loads(bundled.read_text()) == {**generated, "name": ANY}
    task = load_task(bundled)
    out = tmp_path / "plan"
    run_plan(task, out)
    traj = Trajectory.read_csv(out / "trajectory.csv")
    # every written sample, approach and retract and air moves included, by sampling the torch
    # segment against the clamp box (not coal)
    assert _torch_to_clamp(task, traj.q[::2], Z_CLEARABLE).min() >= task.job.cell.margin - 1e-4  # type: ignore[union-attr]
    import json

    rep = json.loads((out / "report.json").read_text())
    assert rep["collision"]["min_distance_m"] >= rep["collision"]["margin_m"]


def test_a_study_worker_caches_the_clearance_nlp_apart_from_the_plain_one() -> None:
    from weldopt.study.point import nlp_for

    task = load_task(EXAMPLE.with_name("job_clamp.toml"))
    assert task.job is not None
    js = task.job.seams[0]
    samples = discretize(js.seam, js.orientation, js.step)
    kept = nlp_for(task.robot, samples, task.optimize, 3)
    plain = nlp_for(task.robot, samples, task.optimize, 0)
    assert (kept.clearance_slots, plain.clearance_slots) == (3, 0)
    assert nlp_for(task.robot, samples, task.optimize, 3).solver is kept.solver  # reused


def test_measure_gives_the_distances_linearize_measures(tmp_path: Path) -> None:
    from weldopt.planning.seam.clearance import linearize, measure

    task = load_task(_write(tmp_path, _task_text(Z_CLEARABLE, 20.0)))
    assert task.job is not None
    clearance = SeamClearance(build_collision_model(task.robot, task.job.cell), 0.05)
    q = np.asarray(task.robot.home) + np.random.default_rng(2).uniform(-0.3, 0.3, (5, 6))
    d = measure(clearance, q)
    assert len(d) > 5 * len(clearance.model.pairs)  # the approach and retract lines too
    np.testing.assert_allclose(d, linearize(clearance, q)[1], atol=1e-12)
