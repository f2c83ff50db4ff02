"""Independent verification of sampled trajectories (weldopt.planning.checks.verify), with negative controls."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from _paths import planned
from hypothesis import given, settings
from hypothesis import strategies as st

from weldopt.core.trajectory import Trajectory
from weldopt.errors import InputError, LimitViolation
from weldopt.planning.checks.verify import (
    SAMPLING_RTOL,
    finite_differences,
    noise_floor,
    tcp_speed,
    verify_trajectory,
)
from weldopt.planning.timing.time_law import joint_move


def _replace(tr: Trajectory, **arrays: np.ndarray) -> Trajectory:
    return dataclasses.replace(tr, **arrays)


def _bump(n: int, k: int, width: int, height: float) -> np.ndarray:
    """A smooth (cosine) bump of ``height`` centred on sample ``k``."""
    x = np.arange(n) - k
    return np.where(np.abs(x) <= width, 0.5 * height * (1 + np.cos(np.pi * x / max(width, 1))), 0.0)


def _synthetic(q: np.ndarray, dt: float, phase: str = "approach") -> Trajectory:
    """A trajectory from positions alone, with consistent finite-difference qd/qdd."""
    d1, d2, _ = finite_differences(q, dt)
    n = len(q)
    return Trajectory(np.arange(n) * dt, q, d1, d2, np.full(n, phase), np.zeros(n, bool))


# ------------------------------------------------------------------ positives
def test_a_planned_trajectory_verifies():
    task, path, plan = planned("seam_l")
    ver = verify_trajectory(
        task.robot,
        plan.trajectory,
        samples=path.samples,
        speed=task.speed,
        workpiece=task.workpiece,
    )
    ver.raise_for_violations()
    assert ver.ok and not ver.violations
    assert ver.tcp_speed_error < 1e-6 and ver.steady_samples > 0.95 * np.count_nonzero(
        plan.trajectory.arc_on
    )
    assert ver.seam_error < 1e-9
    assert ver.min_plane_distance >= -1e-12
    assert np.all(ver.velocity_consistency <= 1.0) and np.all(ver.acceleration_consistency <= 1.0)
    assert np.all(ver.position_margin > 0)
    # the auto-detected steady part agrees with the plan's cruise windows
    ver2 = verify_trajectory(
        task.robot, plan.trajectory, speed=task.speed, steady=plan.cruise_windows
    )
    assert ver2.tcp_speed_error < 1e-6 and abs(ver2.steady_samples - ver.steady_samples) < 10
    json.dumps(ver.as_dict())
    assert "violation" in ver.summary


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dt=st.sampled_from([0.001, 0.002, 0.004, 0.01]),
)
def test_finite_differences_of_a_sampled_jerk_limited_move_never_exceed_its_limits(seed, dt):
    """The Peano-kernel argument: sampled differences are means of the true derivatives."""
    task, _, _ = planned("seam_line")
    robot = task.robot
    rng = np.random.default_rng(seed)
    lim = robot.limits
    a = rng.uniform(lim.position_lower, lim.position_upper) * 0.9
    b = rng.uniform(lim.position_lower, lim.position_upper) * 0.9
    move = joint_move(a, b, lim, grid=dt)
    tau = np.arange(int(round(move.duration / dt)) + 1) * dt
    q, qd, qdd, _ = move.joint_state(tau)
    tr = Trajectory(tau, q, qd, qdd, np.full(len(tau), "approach"), np.zeros(len(tau), bool))
    ver = verify_trajectory(robot, tr)
    assert ver.ok, ver.violations
    for name, tol in ver.tolerance.items():
        assert getattr(ver, f"{name}_ratio").max() <= 1.0 + tol


def test_the_consistency_bounds_are_tight_on_a_constant_jerk():
    """qd - D1 = j dt^2 / 6 and qdd - D2 = 0 exactly for a cubic: the bound j dt^2/6 is attained."""
    dt, j = 0.004, 50.0
    t = np.arange(200) * dt
    q = np.outer(j * t**3 / 6.0, np.ones(6))
    d1, d2, d3 = finite_differences(q, dt, at_rest_ends=False)
    np.testing.assert_allclose(d3, j, rtol=1e-6)
    np.testing.assert_allclose(
        (j * t**2 / 2)[1:-1, None] - d1[1:-1], -j * dt**2 / 6, rtol=1e-6, atol=1e-12
    )
    np.testing.assert_allclose((j * t)[1:-1, None] - d2[1:-1], 0.0, atol=1e-8)


def test_tcp_speed_is_exact_on_a_circle():
    dt, v, R = 0.004, 0.5, 0.05
    th = v * np.arange(100) * dt / R
    p = np.column_stack([R * np.cos(th), R * np.sin(th), np.zeros_like(th)])
    np.testing.assert_allclose(tcp_speed(p, dt)[1:-1], v, rtol=1e-10)


def test_noise_floor_is_negligible_at_the_default_grid():
    assert noise_floor(np.pi, 0.004, 3) / 100.0 < 1e-5  # of a 100 rad/s^3 jerk limit
    assert noise_floor(np.pi, 0.004, 1) / 3.0 < 1e-9


# ------------------------------------------------------------------ negative controls
def test_a_velocity_spike_is_caught():
    task, path, plan = planned("seam_line")
    tr = plan.trajectory
    k = int(np.flatnonzero(tr.phase == "weld")[len(tr) // 4])
    q = tr.q.copy()
    q[:, 0] += _bump(len(tr), k, 3, 0.05)  # 5 cm-rad bump on q1 over 6 samples: ~ 8 rad/s
    bad = _replace(tr, q=q)
    ver = verify_trajectory(task.robot, bad, samples=path.samples, speed=task.speed)
    assert not ver.ok
    quantities = {v.quantity for v in ver.violations if v.joint == 0}
    assert {"velocity", "acceleration", "jerk"} <= quantities
    vel = next(v for v in ver.violations if v.quantity == "velocity")
    assert (
        vel.ratio > 1.5 and abs(vel.sample - k) <= 3 and vel.time == pytest.approx(tr.t[vel.sample])
    )
    assert ver.velocity_ratio[0] > 1.5 and ver.velocity_ratio[1:].max() < 1.0
    assert "seam_error" in {v.quantity for v in ver.violations}  # the TCP leaves the seam too
    with pytest.raises(LimitViolation) as exc:
        verify_trajectory(task.robot, bad).raise_for_violations()
    assert (
        exc.value.joint == 0
        and exc.value.ratio > 1.0
        and exc.value.quantity in ("velocity", "acceleration", "jerk")
    )
    assert "q1" in str(exc.value)


def test_a_jerk_violation_just_over_the_tolerance_is_caught():
    """A cubic with jerk (1 + 10 SAMPLING_RTOL) x the limit fails; at the limit it passes."""
    task, _, _ = planned("seam_line")
    robot = task.robot
    dt, n = 0.004, 45
    t = (np.arange(n) - n // 2) * dt  # |qdd| = j |t| <= 8.8 rad/s^2, |qd| <= 0.4 rad/s
    for factor, ok in ((1.0, True), (1.0 + 10 * SAMPLING_RTOL, False)):
        q = np.tile(robot.home, (n, 1)).astype(float)
        q[:, 2] += robot.limits.jerk[2] * factor * t**3 / 6.0
        ver = verify_trajectory(robot, _synthetic(q, dt), at_rest_ends=False)
        jerk = [v for v in ver.violations if v.quantity == "jerk"]
        assert bool(jerk) is (not ok), (factor, ver.jerk_ratio[2] - 1)
        assert ver.jerk_ratio[2] == pytest.approx(factor, abs=1e-7)


def test_stored_velocities_that_do_not_match_the_positions_are_caught():
    task, _, plan = planned("seam_line")
    tr = plan.trajectory
    qd = tr.qd.copy()
    qd[1000:1010, 3] += 0.01  # below the velocity limit, but not the derivative of q
    ver = verify_trajectory(task.robot, _replace(tr, qd=qd))
    bad = [v for v in ver.violations if v.quantity == "velocity_consistency"]
    assert len(bad) == 1 and bad[0].joint == 3 and 1000 <= bad[0].sample < 1010
    assert ver.velocity_ratio.max() < 1.0  # the positions are fine


def test_a_weld_at_the_wrong_speed_is_caught():
    task, path, plan = planned("seam_line")
    ver = verify_trajectory(
        task.robot, plan.trajectory, speed=1.2 * task.speed
    )  # auto-detected plateau
    bad = [v for v in ver.violations if v.quantity == "tcp_speed"]
    assert bad and bad[0].value == pytest.approx(task.speed, rel=1e-6)
    ver = verify_trajectory(
        task.robot, plan.trajectory, speed=1.002 * task.speed, steady=plan.cruise_windows
    )
    assert [v.quantity for v in ver.violations] == ["tcp_speed"]
    assert ver.tcp_speed_error == pytest.approx(0.002 / 1.002, rel=1e-3)
    ver = verify_trajectory(
        task.robot, plan.trajectory, speed=1.0005 * task.speed, steady=plan.cruise_windows
    )
    assert ver.ok  # 0.05 % is within SPEED_RTOL


def test_a_trajectory_off_the_seam_is_caught():
    task, path, plan = planned("seam_line")
    shifted = path.samples.p + np.array([0.0, 0.0, 2e-4])  # the seam 0.2 mm higher
    ver = verify_trajectory(task.robot, plan.trajectory, samples=shifted)
    bad = [v for v in ver.violations if v.quantity == "seam_error"]
    assert bad and bad[0].value == pytest.approx(2e-4, rel=1e-6)


def test_positions_outside_the_limits_and_crossing_the_plate_are_caught():
    task, _, plan = planned("seam_line")
    tr = plan.trajectory
    lim = task.robot.limits
    q = tr.q.copy()
    k = 100
    q[:, 4] += _bump(
        len(tr), k, 400, lim.position_upper[4] + 0.01 - q[k, 4]
    )  # smooth, slow excursion
    ver = verify_trajectory(task.robot, _replace(tr, q=q))
    assert any(v.quantity == "position" and v.joint == 4 for v in ver.violations)
    assert ver.position_margin[4] < 0
    wp = task.workpiece
    moved = dataclasses.replace(wp, point=wp.point + 0.01 * wp.normal)  # the plate 1 cm closer
    ver = verify_trajectory(task.robot, tr, workpiece=moved)
    assert any(v.quantity == "torch_side" for v in ver.violations)


def test_a_trajectory_that_does_not_start_at_rest_is_caught():
    task, _, plan = planned("seam_line")
    tr = plan.trajectory
    k = int(np.argmax(np.abs(tr.qd).max(axis=1)))  # start in mid-motion
    part = Trajectory(
        tr.t[k:] - tr.t[k], tr.q[k:], tr.qd[k:], tr.qdd[k:], tr.phase[k:], tr.arc_on[k:]
    )
    assert not verify_trajectory(task.robot, part).ok
    assert verify_trajectory(task.robot, part, at_rest_ends=False).ok


def test_malformed_trajectories_are_input_errors():
    task, _, plan = planned("seam_line")
    tr = plan.trajectory
    with pytest.raises(InputError):
        verify_trajectory(
            task.robot,
            Trajectory(tr.t[:3], tr.q[:3], tr.qd[:3], tr.qdd[:3], tr.phase[:3], tr.arc_on[:3]),
        )
    t = tr.t.copy()
    t[5:] += 1e-3
    with pytest.raises(InputError, match="uniform"):
        verify_trajectory(task.robot, _replace(tr, t=t))


def test_the_time_laws_poses_shared_with_the_verification_are_the_samples_fk():
    """TimedPlan.tcp (the batched MDH product) against Pinocchio's FK, and the verification with
    it equal to the one computing its own FK; a pose array of the wrong shape is refused."""
    task, path, plan = planned("seam_l")
    tr = plan.trajectory
    assert plan.tcp is not None and not plan.tcp.flags.writeable
    np.testing.assert_allclose(plan.tcp, task.robot.fk(tr.q, task.frame), atol=1e-12)
    kw = dict(samples=path.samples, speed=task.speed, workpiece=task.workpiece, frame=task.frame)
    own = verify_trajectory(task.robot, tr, **kw)
    shared = verify_trajectory(task.robot, tr, tcp=plan.tcp, **kw)
    assert json.dumps(shared.as_dict()) == json.dumps(own.as_dict())
    moved = plan.tcp.copy()
    moved[:, 2, 3] += 1e-3  # the verification reads the poses it is given
    assert verify_trajectory(task.robot, tr, tcp=moved, **kw).seam_error > 0.9e-3
    with pytest.raises(InputError, match="tcp must be"):
        verify_trajectory(task.robot, tr, tcp=plan.tcp[1:], **kw)


def _polyline_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance to every segment of the polyline, the smallest (brute force)."""
    a, ab = poly[:-1], np.diff(poly, axis=0)
    ap = points[:, None, :] - a
    u = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    return np.linalg.norm(ap - u[..., None] * ab, axis=-1).min(axis=1)


@pytest.mark.parametrize("shape", ["line", "corner", "arc", "zigzag"])
def test_the_seam_distance_is_the_distance_to_the_polyline_near_it_and_never_less_far_off(
    shape, rng
):
    from weldopt.planning.timing.tcp_path import segment_distances

    h = 0.002  # a seam's step
    s = np.arange(0.0, 0.2 + h / 2, h)
    if shape == "line":
        poly = np.c_[s, 0.3 * s, np.zeros_like(s)]
    elif shape == "corner":  # 90 degrees at s = 0.1
        poly = np.c_[np.minimum(s, 0.1), np.maximum(s - 0.1, 0.0), np.zeros_like(s)]
    elif shape == "arc":  # radius 0.05 m
        poly = np.c_[0.05 * np.cos(s / 0.05), 0.05 * np.sin(s / 0.05), 0.01 * s]
    else:  # sharp 120-degree turns every 2 cm
        tri = np.abs((s / 0.02) % 2.0 - 1.0) * 0.02 * np.sqrt(3.0)
        poly = np.c_[s, tri, np.zeros_like(s)]
    # TCP points near the seam: within half a step of a point on it
    j = rng.integers(0, len(poly) - 1, 4000)
    on = poly[j] + rng.uniform(0, 1, (4000, 1)) * (poly[j + 1] - poly[j])
    near = on + rng.normal(0.0, 1.0, (4000, 3)) * (0.25 * h)
    np.testing.assert_allclose(
        segment_distances(near, poly), _polyline_distance(near, poly), rtol=0, atol=1e-15
    )
    # anywhere: never nearer than the polyline is
    far = rng.uniform(-0.1, 0.3, (4000, 3))
    assert np.all(segment_distances(far, poly) >= _polyline_distance(far, poly) - 1e-15)
    # a recorded path that pauses: repeated vertices change nothing
    paused = np.repeat(poly, rng.integers(1, 5, len(poly)), axis=0)
    np.testing.assert_allclose(
        segment_distances(near, paused), _polyline_distance(near, poly), rtol=0, atol=1e-15
    )
