"""The time law: limits after sampling, travel speed, approach/retract, errors (weldopt.planning.seam.timeline and the modules under it)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from _paths import bundled, ik_path, planned, timed, with_seam
from hypothesis import given, settings
from hypothesis import strategies as st

from weldopt.core.trajectory import PHASES, Trajectory
from weldopt.core.workpiece import TORCH_SIDE_TOL
from weldopt.errors import Infeasible, InputError
from weldopt.planning.checks.verify import verify_trajectory
from weldopt.planning.seam.travel_speed import LIMIT_MARGIN, seam_pieces
from weldopt.planning.timing.joint_path import JointPath
from weldopt.planning.timing.path_bounds import path_bounds, speed_limit
from weldopt.planning.timing.time_law import joint_move, time_path

SEAMS = ["seam_line", "seam_l", "seam_arc"]


def _tcp(task, q):
    return task.robot.fk(q, task.frame)[:, :3, 3]


# ------------------------------------------------------------------ limits
@pytest.mark.parametrize("name", SEAMS)
def test_every_limit_ratio_is_at_most_one_after_sampling(name):
    task, path, plan = planned(name)
    ver = verify_trajectory(
        task.robot,
        plan.trajectory,
        samples=path.samples,
        speed=task.speed,
        workpiece=task.workpiece,
    )
    assert ver.ok, ver.violations
    for q, tol in ver.tolerance.items():
        assert getattr(ver, f"{q}_ratio").max() <= 1.0 + tol, q
    # the analytic samples of the time law itself: <= 1 to rounding
    for q, r in plan.peak_ratios.items():
        assert r.max() <= 1.0 + 1e-9, (q, r)
    # the limits are used, not just respected: jerk-limited moves reach the jerk limit
    assert plan.peak_ratios["jerk"].max() > 0.99


@pytest.mark.parametrize("name", SEAMS)
def test_joint_positions_stay_within_limits(name):
    task, _, plan = planned(name)
    assert task.robot.limits.within_position(plan.trajectory.q).all()


@settings(max_examples=12, deadline=None)
@given(fraction=st.floats(0.02, 0.97))
def test_retimed_seam_stays_within_limits_at_any_feasible_speed(fraction):
    """Dense evaluation of the chain rule along the ruckig law: every joint within its limits."""
    task, path, _ = planned("seam_line")
    lim = task.robot.limits
    jp = JointPath(path.s, path.q, label="seam")
    v = fraction * speed_limit(jp, lim).speed
    law = time_path(jp, lim, v)
    tau = np.linspace(0.0, law.duration, 20001)
    q, qd, qdd, qddd = law.joint_state(tau)
    assert (np.abs(qd) / lim.velocity).max() <= 1.0 + 1e-9
    assert (np.abs(qdd) / lim.acceleration).max() <= 1.0 + 1e-9
    assert (np.abs(qddd) / lim.jerk).max() <= 1.0 + 1e-9
    s, sd, _, _ = law.s_state(tau)
    assert sd.min() >= -1e-12 and sd.max() <= v * (1 + 1e-12)
    assert s[-1] == pytest.approx(path.s[-1], abs=1e-12)


def test_local_bounds_are_no_slower_than_whole_path_bounds():
    task, path, _ = planned("seam_line")
    jp = JointPath(path.s, path.q)
    lim = task.robot.limits
    v = 0.5 * speed_limit(jp, lim).speed
    local, whole = path_bounds(jp, lim, v), path_bounds(jp, lim, v, local=False)
    assert local.ramp_time <= whole.ramp_time
    assert local.region < whole.region  # the ramps' stretches, not the whole seam
    assert np.all(local.sup_norms <= whole.sup_norms + 1e-15)


def test_spline_suprema_are_exact():
    """The per-interval suprema bound a dense evaluation and are attained by it."""
    _, path, _ = planned("seam_arc")
    jp = JointPath(path.s, path.q)
    s = np.linspace(path.s[0], path.s[-1], 200001)
    sup = jp.sup_norms()
    for order in (1, 2, 3):
        dense = np.abs(jp(s, order)).max(axis=0)
        assert np.all(dense <= sup[order - 1] * (1 + 1e-12) + 1e-12)
        assert np.all(dense >= sup[order - 1] * (1 - 1e-3) - 1e-9)


def test_profile_evaluation_matches_ruckig_at_time():
    """The vectorised profile evaluation (for the jerk) agrees with ruckig's own at_time."""
    from ruckig import InputParameter, Ruckig
    from ruckig import Trajectory as RT

    task, _, _ = planned("seam_line")
    lim = task.robot.limits
    a, b = np.array(task.robot.home), np.array([0.3, -0.5, 0.9, -0.4, 0.2, 1.0])
    move = joint_move(a, b, lim)
    otg, inp, tr = Ruckig(6), InputParameter(6), RT(6)
    inp.current_position, inp.target_position = a.tolist(), b.tolist()
    inp.current_velocity = inp.current_acceleration = [0.0] * 6
    inp.target_velocity = inp.target_acceleration = [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
        lim.velocity.tolist(),
        lim.acceleration.tolist(),
        lim.jerk.tolist(),
    )
    otg.calculate(inp, tr)
    assert tr.duration == pytest.approx(move.duration, abs=1e-12)
    tau = np.linspace(0, move.duration, 357)
    ours = move.joint_state(tau)
    for k, tk in enumerate(tau):
        p, v, acc = tr.at_time(float(tk))
        np.testing.assert_allclose(ours[0, k], p, atol=1e-12)
        np.testing.assert_allclose(ours[1, k], v, atol=1e-12)
        np.testing.assert_allclose(ours[2, k], acc, atol=1e-10)


# ------------------------------------------------------------------ travel speed
@pytest.mark.parametrize("name", SEAMS)
def test_steady_weld_speed_is_the_travel_speed_within_0_1_percent(name):
    """Measured from FK of the sampled q on the cruise windows (times only from the plan)."""
    task, _, plan = planned(name)
    tr = plan.trajectory
    p = _tcp(task, tr.q)
    v = np.linalg.norm(p[2:] - p[:-2], axis=1) / (2 * tr.dt)  # plain central chords, own code
    t = tr.t[1:-1]
    errs, covered = [], 0.0
    for t0, t1 in plan.cruise_windows:
        m = (t - tr.dt >= t0) & (t + tr.dt <= t1)
        errs.append(np.abs(v[m] - task.speed).max() / task.speed)
        covered += t1 - t0
    assert max(errs) < 1e-3
    # the steady part is the weld, apart from the short ramps (and the dwells)
    moving = sum(s.duration for s in plan.segments if s.kind == "seam")
    assert covered > 0.99 * moving
    assert len(plan.cruise_windows) == sum(s.kind == "seam" for s in plan.segments)


def test_weld_phase_covers_the_seam_and_arc_flags():
    task, path, plan = planned("seam_l")  # dwell_start = dwell_end = 0.5 s
    tr = plan.trajectory
    weld = tr.phase == "weld"
    assert np.array_equal(tr.arc_on, weld)  # the arc is on exactly in the weld phase
    k0, k1 = np.flatnonzero(weld)[[0, -1]]
    # arc strikes at rest on the seam start, and stays there for the dwell
    n_dwell = int(round(task.timing.dwell_start / tr.dt))
    np.testing.assert_allclose(
        tr.q[k0 : k0 + n_dwell + 1], np.repeat(path.q[:1], n_dwell + 1, 0), atol=1e-12
    )
    assert np.abs(tr.qd[k0 : k0 + n_dwell + 1]).max() == 0.0
    # crater fill: at rest on the seam end for at least dwell_end before the arc goes off
    n_end = int(round(task.timing.dwell_end / tr.dt))
    np.testing.assert_allclose(
        tr.q[k1 - n_end + 1 : k1 + 1], np.repeat(path.q[-1:], n_end, 0), atol=1e-12
    )
    # phases occur in order
    order = [PHASES.index(p) for p in tr.phase]
    assert np.all(np.diff(order) >= 0)
    assert plan.phase_durations["weld"] == pytest.approx((k1 - k0 + 1) * tr.dt, abs=tr.dt)
    # the seam arc length goes from 0 to the length, monotonically
    assert tr.s[0] == 0.0 and tr.s[-1] == pytest.approx(path.s[-1])
    assert np.all(np.diff(tr.s) >= -1e-15)


def test_the_torch_stops_at_the_corner():
    task, path, plan = planned("seam_l")
    assert seam_pieces(path.samples, task.seam) == [(0, 150), (150, 250)]
    corner = path.samples.waypoint_sample[1]
    tr = plan.trajectory
    at = np.flatnonzero(np.abs(tr.q - path.q[corner]).max(axis=1) < 1e-12)
    assert at.size >= 1 and np.abs(tr.qd[at]).max() == 0.0 and np.abs(tr.qdd[at]).max() == 0.0
    np.testing.assert_allclose(
        _tcp(task, tr.q[at]), np.repeat(path.samples.p[corner : corner + 1], at.size, 0), atol=1e-9
    )


# ------------------------------------------------------------------ approach and retract
@pytest.mark.parametrize("name", ["seam_line", "seam_l"])
def test_approach_ends_exactly_at_the_seam_start_at_rest(name):
    task, path, plan = planned(name)
    tr = plan.trajectory
    k0 = int(np.flatnonzero(tr.phase == "weld")[0])
    assert tr.t[k0] == pytest.approx(plan.weld_window[0], abs=1e-12)
    np.testing.assert_allclose(tr.q[k0], path.q[0], atol=1e-12)
    assert np.abs(tr.qd[k0]).max() < 1e-12 and np.abs(tr.qdd[k0]).max() < 1e-12
    np.testing.assert_allclose(_tcp(task, tr.q[k0 : k0 + 1])[0], path.samples.p[0], atol=1e-9)
    # the last approach sample is one step before, on the torch axis, arriving slowly
    p_prev = _tcp(task, tr.q[k0 - 1 : k0])[0]
    axis = task.robot.fk(path.q[0], task.frame)[:3, 2]
    d = path.samples.p[0] - p_prev
    assert np.linalg.norm(d) <= task.timing.approach_speed * tr.dt
    assert np.linalg.norm(np.cross(d, axis)) < 1e-9
    # the retract starts at the seam end at rest; the motion starts and ends at home at rest
    k2 = int(np.flatnonzero(tr.phase == "retract")[0])
    np.testing.assert_allclose(tr.q[k2], path.q[-1], atol=1e-12)
    assert np.abs(tr.qd[k2]).max() < 1e-12
    for k in (0, -1):
        np.testing.assert_allclose(tr.q[k], task.robot.home, atol=1e-12)
        assert np.abs(tr.qd[k]).max() == 0.0 and np.abs(tr.qdd[k]).max() == 0.0


def test_approach_line_is_straight_along_the_torch_axis_at_most_the_approach_speed():
    task, path, plan = planned("seam_line")
    tr = plan.trajectory
    seg = next(s for s in plan.segments if s.name == "approach line")
    m = (tr.t >= seg.t_start - 1e-12) & (tr.t <= seg.t_end + 1e-12)
    p = _tcp(task, tr.q[m])
    axis = task.robot.fk(path.q[0], task.frame)[:3, 2]
    off = p - path.samples.p[0]
    assert np.linalg.norm(np.cross(off, axis), axis=1).max() < 1e-9
    assert (off @ axis).min() == pytest.approx(-task.timing.standoff, abs=1e-9)
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / tr.dt
    assert v.max() <= task.timing.approach_speed * (1 + 1e-9)


@pytest.mark.parametrize("name", SEAMS)
def test_tcp_stays_on_the_torch_side_of_the_plate(name):
    task, _, plan = planned(name)
    tr = plan.trajectory
    wp = task.workpiece
    dist = (_tcp(task, tr.q) - wp.point) @ wp.normal
    assert dist.min() >= -TORCH_SIDE_TOL
    off_seam = tr.phase != "weld"
    assert dist[off_seam].min() >= -1e-12
    assert plan.min_plane_distance["approach"] >= -1e-12


def test_crossing_the_plate_is_infeasible_naming_phase_and_time():
    task, path, _ = planned("seam_line")
    wp = task.workpiece
    flipped = dataclasses.replace(
        task, workpiece=dataclasses.replace(wp, point=wp.point + 0.02 * wp.normal)
    )
    with pytest.raises(Infeasible, match=r"during the approach at t = \d+\.\d+ s") as exc:
        timed(flipped, path)
    assert exc.value.sample is not None


def test_home_can_be_overridden():
    task, path, _ = planned("seam_line")
    home = np.array([0.2, -0.9, 0.5, 0.1, -1.1, 0.3])
    plan = timed(task, path, home=home)
    np.testing.assert_allclose(plan.trajectory.q[[0, -1]], [home, home], atol=1e-12)
    with pytest.raises(InputError):
        timed(task, path, home=[9.0, 0, 0, 0, 0, 0])


# ------------------------------------------------------------------ infeasible and short seams
@pytest.mark.parametrize("name", SEAMS)
def test_infeasible_speed_names_the_joint_the_sample_and_a_feasible_speed(name):
    task, path, _ = planned(name)
    with pytest.raises(Infeasible) as exc:
        timed(task.with_seam(speed=5.0), path)
    e = exc.value
    assert 0 <= e.joint < 6 and 0 <= e.sample < len(path.s) and 0 < e.feasible < 5.0
    msg = str(e)
    assert (
        f"joint q{e.joint + 1}" in msg
        and f"sample {e.sample}" in msg
        and f"can hold, ramps included, is {e.feasible:.4g} m/s" in msg
    )
    # the constant-speed limit it names is the lowest over all seam pieces
    pieces = [
        JointPath(path.s[a : b + 1], path.q[a : b + 1])
        for a, b in seam_pieces(path.samples, task.seam)
    ]
    # the time law plans against the limits less LIMIT_MARGIN (peaks stay strictly below them)
    lim = task.robot.limits
    f = 1.0 - LIMIT_MARGIN
    planned_lim = dataclasses.replace(
        lim, velocity=lim.velocity * f, acceleration=lim.acceleration * f, jerk=lim.jerk * f
    )
    constant = min(speed_limit(p, planned_lim).speed for p in pieces)
    assert f"highest feasible speed is {constant:.6g} m/s at constant speed" in msg
    # the speed it reports as holdable (ramps included) is below that, and plans and verifies
    assert e.feasible <= constant
    ok = task.with_seam(speed=e.feasible)
    plan = timed(ok, path)
    assert plan.cruise_reached
    ver = verify_trajectory(
        ok.robot, plan.trajectory, samples=path.samples, speed=ok.speed, steady=plan.cruise_windows
    )
    assert ver.ok, ver.violations
    with pytest.raises(Infeasible):
        timed(task.with_seam(speed=1.01 * e.feasible), path)


def test_speed_just_above_the_limit_is_rejected_and_just_below_accepted():
    task, path, _ = planned("seam_line")
    with pytest.raises(Infeasible) as exc:
        timed(task.with_seam(speed=5.0), path)
    v = exc.value.feasible
    with pytest.raises(Infeasible):
        timed(task.with_seam(speed=v * 1.001), path)
    plan = timed(task.with_seam(speed=v * 0.999), path)
    assert plan.peak_ratios["acceleration"].max() <= 1.0 + 1e-9


def test_a_seam_too_short_for_its_ramps_runs_at_a_lower_peak_speed_only_when_asked():
    task = with_seam(bundled("seam_line"), [[0.6, -0.2, 0.1], [0.6, -0.1998, 0.1]])  # 0.2 mm
    path = ik_path(task)
    plan = timed(task, path, short_seam="slow")
    seam = [s for s in plan.segments if s.kind == "seam"]
    assert not plan.cruise_reached and seam[0].cruise is None and seam[0].cruise_reached is False
    assert 0.0 < seam[0].peak_speed < task.speed
    assert plan.report()["cruise_reached"] is False
    ver = verify_trajectory(
        task.robot,
        plan.trajectory,
        samples=path.samples,
        speed=task.speed,
        workpiece=task.workpiece,
    )
    assert ver.ok and ver.steady_samples == 0 and ver.tcp_speed_error is None
    # the default (what `weldopt plan` does): the travel speed is held or the plan fails, with
    # a speed that is held
    with pytest.raises(Infeasible, match="cannot be held on the seam") as exc:
        timed(task, path)
    held = exc.value.feasible
    assert 0.0 < held < task.speed and f"can hold is {held:.4g} m/s" in str(exc.value)
    assert timed(task.with_seam(speed=held), path).cruise_reached


# ------------------------------------------------------------------ output
def test_samples_lie_on_one_grid_from_zero():
    task, _, plan = planned("seam_l")
    tr = plan.trajectory
    np.testing.assert_array_equal(tr.t, np.arange(len(tr)) * task.timing.dt)
    assert tr.qddd is not None and tr.qddd.shape == tr.q.shape
    assert sum(plan.phase_durations.values()) == pytest.approx(tr.duration, abs=1e-9)


def test_report_is_json_and_csv_round_trips(tmp_path):
    task, path, plan = planned("seam_line")
    rep = json.loads(json.dumps(plan.report()))
    assert set(rep["phase_durations_s"]) == set(PHASES)
    assert len(rep["peak_ratio"]["jerk"]) == 6 and max(rep["peak_ratio"]["velocity"]) <= 1.0
    assert rep["feasible_speed_limited_by"]["joint"].startswith("q")
    f = plan.trajectory.write_csv(tmp_path / "trajectory.csv")
    assert f.read_text().splitlines()[0].startswith("t,q1,q2,q3,q4,q5,q6")
    back = Trajectory.read_csv(f)
    np.testing.assert_array_equal(back.q, plan.trajectory.q)
    a = verify_trajectory(task.robot, back, samples=path.samples, speed=task.speed)
    b = verify_trajectory(task.robot, plan.trajectory, samples=path.samples, speed=task.speed)
    np.testing.assert_array_equal(a.jerk_ratio, b.jerk_ratio)
    assert a.ok


def test_invalid_inputs_are_rejected():
    task, path, _ = planned("seam_line")
    with pytest.raises(InputError):
        timed(task, path, short_seam="fast")
    with pytest.raises(InputError):
        timed(task, dataclasses.replace(path, q=path.q[:-1]))
    with pytest.raises(InputError):
        JointPath(np.array([0.0, 0.0]), np.zeros((2, 6)))


def test_verified_ratios_of_the_bundled_plan_are_at_most_one():
    """Finite differences of the sampled trajectory never exceed a limit, not even by round-off."""
    task, path, _ = planned("seam_line")
    plan = timed(task, path)
    ver = verify_trajectory(
        task.robot,
        plan.trajectory,
        samples=path.samples,
        speed=task.speed,
        steady=plan.cruise_windows,
    )
    for ratio in (ver.velocity_ratio, ver.acceleration_ratio, ver.jerk_ratio):
        assert np.all(ratio <= 1.0)
    assert max(r.max() for r in plan.peak_ratios.values()) <= 1.0


@pytest.mark.parametrize(
    "name", ["seam_line", "seam_kuka_kr10r1420", "seam_abb_irb1600_6_120", "seam_fanuc_m10ia"]
)
def test_lines_solved_at_once_equal_the_iterative_continuation_point_by_point(name):
    """The closed-form continuation of the approach/retract lines against the reference: the
    iterative IK of each point from the previous point's solution (and FK round trips)."""
    import weldopt.planning.timing.lines as lines
    from weldopt.resources import example_path
    from weldopt.runs.plan import plan_task_seam
    from weldopt.taskfile import load_task

    task = load_task(example_path(f"{name}.toml"))
    path = plan_task_seam(task).path
    robot = task.robot
    for q0 in (path.q[0], path.q[-1]):
        T0 = robot.fk(q0, task.frame)
        d = -task.timing.standoff * T0[:3, 2]
        line = lines.line_path(robot, q0, d, 0.002, frame=task.frame)
        poses = np.repeat(T0[None], len(line.s) - 1, axis=0)
        poses[:, :3, 3] = T0[:3, 3] + line.s[1:, None] * d / np.linalg.norm(d)
        assert lines._closed_form_continuation(robot, poses, q0, task.frame) is not None
        ref = lines._iterative_continuation(robot, poses, line.s, q0, task.frame, "reference")
        np.testing.assert_array_equal(line.q[0], q0)
        np.testing.assert_allclose(line.q[1:], ref, atol=1e-9)
        np.testing.assert_allclose(robot.fk(line.q[1:], task.frame), poses, atol=1e-11)


def test_a_robot_the_closed_form_does_not_solve_gets_its_lines_by_the_iterative_ik():
    import weldopt.planning.timing.lines as lines
    from weldopt.kinematics.mdh import MDHRow
    from weldopt.kinematics.robot import Robot

    task, _, _ = planned("seam_line")
    rows = list(task.robot.rows)
    rows[4] = MDHRow(
        rows[4].alpha, rows[4].d + 0.03, rows[4].theta_offset, rows[4].r
    )  # offset wrist
    robot = Robot.from_mdh(rows)
    with pytest.raises(InputError):
        robot.ik_batch(robot.fk(robot.home)[None])
    q0 = np.asarray(robot.home, dtype=float)
    T0 = robot.fk(q0)
    line = lines.line_path(robot, q0, -0.02 * T0[:3, 2], 0.004, frame="flange")
    assert len(line.s) == 6
    p = robot.fk(line.q)[:, :3, 3]
    np.testing.assert_allclose(p, T0[:3, 3] - line.s[:, None] * T0[:3, 2], atol=1e-11)
    np.testing.assert_allclose(
        robot.fk(line.q)[:, :3, :3], np.repeat(T0[None, :3, :3], 6, 0), atol=1e-11
    )
