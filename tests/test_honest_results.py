"""Results that are not what was asked are failures (issue 10).

The travel speed is held or the plan fails with a speed that is held; joint torques are
certified against independent references (Pinocchio's gravity, finite differences of the
potential energy, M qdd + h); absurd inputs get a message naming what really fails.
"""

from __future__ import annotations

import dataclasses
import pickle
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from _paths import bundled, planned, seam_plan_of, timed, with_seam, with_timing

from weldopt import load_robot
from weldopt.ceilings import MAX_SOLVER_ITERATIONS, MAX_TRAJECTORY_SAMPLES
from weldopt.cli import main
from weldopt.core.trajectory import Trajectory
from weldopt.errors import (
    EulerSingularity,
    Infeasible,
    InputError,
    LimitViolation,
    RobotFileError,
    SolverFailed,
    TaskFileError,
    Unreachable,
    WeldoptError,
)
from weldopt.planning.checks.verify import verify_trajectory
from weldopt.planning.seam.branches import MAX_JUMP, seed_branches
from weldopt.planning.seam.nlp import build_seam_nlp
from weldopt.planning.timing.time_law import RUCKIG_MAX_DURATION, joint_move
from weldopt.resources import example_path
from weldopt.taskfile import load_task

ROBOT_FILE = Path(__file__).resolve().parents[1] / "robot" / "simsys6.toml"
SEAM_LINE = example_path().parent / "seam_line.toml"


def _task_file(tmp_path: Path, *, robot: Path = ROBOT_FILE, extra: str = "", **seam: str) -> Path:
    """``seam_line.toml`` with its robot as a path, seam keys replaced and tables appended."""
    text = SEAM_LINE.read_text().replace('robot = "simsys6"', f'robot = "{robot}"')
    for key, value in seam.items():
        text, n = re.subn(rf"(?m)^{key} = \S+", f"{key} = {value}", text)
        assert n == 1, key
    f = tmp_path / "task.toml"
    f.write_text(text + "\n" + extra)
    return f


def _robot_file(tmp_path: Path, pattern: str, repl: str) -> Path:
    text, n = re.subn(pattern, repl, ROBOT_FILE.read_text(), flags=re.M)
    assert n >= 1
    f = tmp_path / "robot.toml"
    f.write_text(text)
    return f


def _static(q: np.ndarray, n: int = 8, dt: float = 0.004) -> Trajectory:
    """The robot standing still at ``q`` for ``n`` samples."""
    Q = np.tile(q, (n, 1))
    z = np.zeros_like(Q)
    return Trajectory(
        t=np.arange(n) * dt,
        q=Q,
        qd=z,
        qdd=z.copy(),
        phase=np.array(["approach"] * n),
        arc_on=np.zeros(n, dtype=bool),
    )


# ------------------------------------------------------------------ the travel speed is held
def test_an_unholdable_travel_speed_fails_with_a_speed_that_plans(tmp_path):
    """The issue's case: 1.4 m/s on the default seam used to exit 0 with the TCP at 0.245 m/s."""
    from weldopt.runs.plan import run_plan

    task = load_task(_task_file(tmp_path, speed="1.4"))
    with pytest.raises(Infeasible, match=r"1\.4 m/s cannot be held on the seam") as exc:
        run_plan(task, tmp_path / "fast")
    held = exc.value.feasible
    assert 0.0 < held < 1.4 and f"can hold is {held:.4g} m/s" in str(exc.value)
    assert not (tmp_path / "fast").exists()
    # the reported speed plans, and the TCP (by FK of the samples) reaches it
    ok = run_plan(task.with_seam(speed=held), tmp_path / "held")
    ver = ok.verification
    assert ver.ok and ver.tcp_speed_max == pytest.approx(held, rel=1e-3)
    # just above it the ramps do not fit: a law that runs anyway peaks below the speed
    above = task.with_seam(speed=1.01 * held)
    path = ok.seam.path
    with pytest.raises(Infeasible, match="cannot be held"):
        timed(above, path)
    slow = timed(above, path, short_seam="slow")
    v = verify_trajectory(above.robot, slow.trajectory, speed=above.speed, torques=False)
    assert v.tcp_speed_max < 0.999 * above.speed


@pytest.mark.parametrize("name", ["seam_line", "seam_l", "seam_arc"])
def test_the_holdable_speed_of_every_bundled_seam_plans_and_one_percent_more_fails(name):
    task, path, _ = planned(name)
    with pytest.raises(Infeasible) as exc:
        timed(task.with_seam(speed=50.0), path)
    held = exc.value.feasible
    plan = timed(task.with_seam(speed=held), path)
    assert plan.cruise_reached
    ver = verify_trajectory(
        task.robot, plan.trajectory, samples=path.samples, speed=held, steady=plan.cruise_windows
    )
    assert ver.ok, ver.violations
    with pytest.raises(Infeasible):
        timed(task.with_seam(speed=1.01 * held), path)


# ------------------------------------------------------------------ torques
def test_static_torques_are_gravity_by_pinocchio_and_by_the_potential_energy(robot, rng):
    q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.8
    ver = verify_trajectory(robot, _static(q))
    g_pin = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(ver.peak_torque, np.abs(g_pin), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ver.torque_ratio, np.abs(g_pin) / robot.limits.effort, rtol=1e-9)
    # finite differences of the potential energy: g(q) = dV/dq
    data = robot.model.createData()
    h = 1e-6
    g_fd = np.array(
        [
            (
                pin.computePotentialEnergy(robot.model, data, q + h * e)
                - pin.computePotentialEnergy(robot.model, data, q - h * e)
            )
            / (2 * h)
            for e in np.eye(6)
        ]
    )
    np.testing.assert_allclose(ver.peak_torque, np.abs(g_fd), atol=1e-6 * np.abs(g_fd).max())


@pytest.mark.parametrize("batched", [True, False])
def test_the_batched_torques_are_m_qdd_plus_h_at_every_sample(robot, rng, batched, monkeypatch):
    """joint_torques (all samples in one rneaInParallel call; or one rnea call per sample, for
    a Pinocchio built without OpenMP) against M(q) qdd + h(q, qd) by CRBA and the non-linear
    effects, sample by sample, on random states."""
    from weldopt.planning.checks.torques import joint_torques

    if not batched:
        monkeypatch.delattr(pin, "rneaInParallel")

    K = 50
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    q = rng.uniform(lo, hi, (K, 6)) * 0.9
    qd = rng.uniform(-1.0, 1.0, (K, 6)) * robot.limits.velocity
    qdd = rng.uniform(-1.0, 1.0, (K, 6)) * robot.limits.acceleration
    traj = Trajectory(
        t=np.arange(K) * 0.004,
        q=q,
        qd=qd,
        qdd=qdd,
        phase=np.array(["air"] * K),
        arc_on=np.zeros(K, dtype=bool),
    )
    got = joint_torques(robot, traj)
    model, data = robot.model, robot.model.createData()
    for k in range(K):
        M = pin.crba(model, data, q[k])
        M = np.triu(M) + np.triu(M, 1).T
        tau = M @ qdd[k] + pin.nonLinearEffects(model, data, q[k], qd[k])
        np.testing.assert_allclose(got.tau[k], tau, rtol=1e-10, atol=1e-10 * np.abs(tau).max())
    absmax = np.abs(got.tau).max(axis=0)
    np.testing.assert_array_equal(got.ratio, absmax / robot.limits.effort)


@pytest.mark.parametrize("name", ["seam_line", "seam_l", "seam_arc", "seam_torch"])
def test_the_certified_plans_stay_within_their_effort_limits(name):
    task, path, plan = planned(name)
    tr = plan.trajectory
    ver = verify_trajectory(task.robot, tr, samples=path.samples, speed=task.speed)
    assert ver.ok and np.all(ver.torque_ratio <= 1.0) and np.all(ver.torque_ratio > 0.0)
    # the peak of each joint, recomputed as M(q) qdd + h(q, qd) (CRBA and non-linear effects)
    model, data = task.robot.model, task.robot.model.createData()
    for j in range(6):
        k = int(np.argmin(np.abs(tr.t - ver.peak_torque_time[j])))
        M = pin.crba(model, data, tr.q[k])
        M = np.triu(M) + np.triu(M, 1).T
        tau = M @ tr.qdd[k] + pin.nonLinearEffects(model, data, tr.q[k], tr.qd[k])
        assert abs(tau[j]) == pytest.approx(ver.peak_torque[j], rel=1e-9)
        assert ver.torque_ratio[j] == pytest.approx(abs(tau[j]) / task.robot.limits.effort[j])


@pytest.mark.parametrize(
    ("pattern", "repl"),
    [(r"^effort = .*$", "effort = 1e-6"), (r"^gravity = .*$", "gravity = [0.0, 0.0, -1e30]")],
    ids=["effort-1e-6", "gravity-1e30"],
)
def test_an_arm_that_cannot_hold_itself_is_refused_naming_joint_time_and_torque(
    tmp_path, pattern, repl
):
    from weldopt.runs.plan import run_plan

    robot_file = _robot_file(tmp_path, pattern, repl)
    task = load_task(_task_file(tmp_path, robot=robot_file))
    with pytest.raises(LimitViolation) as exc:
        run_plan(task, tmp_path / "out")
    e = exc.value
    assert e.quantity == "torque" and 0 <= e.joint < 6 and e.ratio > 1e3
    msg = str(e)
    assert re.search(rf"torque of q{e.joint + 1} at \S+ x its limit \(\S+ N m against", msg)
    assert re.search(r"at t = \d+\.\d+ s \(sample \d+\)", msg)
    assert not (tmp_path / "out").exists()
    # the torque named is M(q) qdd + h(q, qd) of that robot at the sample named (the motion is
    # the bundled plan's: effort and gravity do not change the time law)
    robot = load_robot(robot_file)
    _, _, plan = planned("seam_line")
    tr = plan.trajectory
    k = int(re.search(r"\(sample (\d+)\)", msg).group(1))
    torque = float(re.search(r"\((\S+) N m against", msg).group(1))
    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, tr.q[k])
    M = np.triu(M) + np.triu(M, 1).T
    tau = M @ tr.qdd[k] + pin.nonLinearEffects(model, data, tr.q[k], tr.qd[k])
    assert torque == pytest.approx(abs(tau[e.joint]), rel=1e-5)
    assert e.ratio == pytest.approx(torque / robot.limits.effort[e.joint], rel=1e-5)


def test_torques_are_in_the_report(tmp_path):
    from weldopt.runs.plan import run_plan

    out = run_plan(load_task(_task_file(tmp_path)), tmp_path / "out")
    rep = out.report["verification"]
    assert len(rep["torque_ratio"]) == 6 and max(rep["torque_ratio"]) <= 1.0
    assert rep["peak_torque_Nm"] == pytest.approx(
        list(np.array(rep["torque_ratio"]) * rep["effort_limit_Nm"])
    )
    assert "|tau|/effort" in rep["summary"]


# ------------------------------------------------------------------ what really fails
def test_a_travel_speed_of_1e_9_is_refused_with_a_bound_not_blamed_on_the_speed_limit():
    task, path, _ = planned("seam_line")
    with pytest.raises(Infeasible) as exc:
        timed(task.with_seam(speed=1e-9), path)
    msg = str(exc.value)
    assert "too low" in msg and f"{RUCKIG_MAX_DURATION:g} s" in msg
    assert "close to the highest" not in msg
    v_min = float(re.search(r"at least (\S+) m/s", msg).group(1))
    assert v_min * RUCKIG_MAX_DURATION >= path.s[-1]  # the seam fits at that speed
    # and plans (at a coarser dt: 7,500 s at 4 ms would pass MAX_TRAJECTORY_SAMPLES)
    timed(with_timing(task.with_seam(speed=v_min * 1.01), dt=0.01), path)


def test_a_tiny_dt_is_refused_for_its_sample_count_with_a_dt_that_works():
    task, path, _ = planned("seam_line")
    with pytest.raises(Infeasible) as exc:
        timed(with_timing(task, dt=1e-7), path)
    msg = str(exc.value)
    assert f"ceiling of {MAX_TRAJECTORY_SAMPLES:,} samples" in msg and "timing.dt = 1e-07 s" in msg
    assert "close to the highest" not in msg
    dt = float(re.search(r"use timing\.dt >= (\S+) s", msg).group(1))
    plan = timed(with_timing(task, dt=dt), path)
    assert len(plan.trajectory) <= MAX_TRAJECTORY_SAMPLES + 1


def test_a_huge_dwell_is_named_as_the_cause():
    task, path, _ = planned("seam_line")
    with pytest.raises(Infeasible) as exc:
        timed(with_timing(task, dwell_start=1e9), path)
    msg = str(exc.value)
    assert "dwell start (1e+09 s, timing.dwell_start)" in msg and "shorten" in msg
    assert "close to the highest" not in msg


def test_a_tiny_approach_speed_is_a_clear_error_not_ruckigs_code(tmp_path, capsys):
    # the task reader refuses it first, naming the field and the sample count it would need
    f = _task_file(tmp_path, extra="[timing]\napproach_speed = 1e-9\n")
    assert main(["plan", str(f), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "timing.approach_speed" in err and "raise the approach speed" in err
    assert "Traceback" not in err and "-101" not in err
    # the time law on its own says the same in its words, not ruckig's code
    task, path, _ = planned("seam_line")
    with pytest.raises(WeldoptError, match="approach speed 1e-09 m/s is too low") as exc:
        timed(with_timing(task, approach_speed=1e-9), path)
    assert "-101" not in str(exc.value)


def test_a_stand_off_of_a_nanometre_is_refused_as_such_not_blamed_on_the_approach_speed():
    task, path, _ = planned("seam_line")
    with pytest.raises(InputError, match=r"timing\.standoff = 1e-09 m is shorter than 0\.1 mm"):
        timed(with_timing(task, standoff=1e-9), path)
    timed(with_timing(task, standoff=1e-3), path)  # a mm is a stand-off


def test_an_absurd_speed_names_no_infinite_figure():
    task, path, _ = planned("seam_line")
    with pytest.raises(Infeasible) as exc:
        timed(task.with_seam(speed=1e300), path)
    assert "inf " not in str(exc.value) and "more than 1e308" in str(exc.value)


def test_every_ruckig_failure_is_a_solver_failed_with_its_meaning(robot):
    # ruckig returns -101 (ErrorTrajectoryDuration) for a motion longer than 7.6e3 s: the
    # binding's Result enum does not know that code (ValueError); it is named here
    slow = dataclasses.replace(robot.limits, velocity=np.full(6, 1e-5))
    with pytest.raises(SolverFailed) as exc:
        joint_move(robot.home, robot.home + 0.5, slow, grid=0.004)
    assert exc.value.status == "ErrorTrajectoryDuration"
    assert "(-101)" in str(exc.value) and "exceeds its numerical limits" in str(exc.value)
    # ruckig's own exception (an invalid limit) too
    bad = dataclasses.replace(robot.limits, jerk=np.full(6, 1e-300))
    with pytest.raises(SolverFailed, match=r"ErrorExecutionTimeCalculation \(-110\)") as exc:
        joint_move(robot.home, robot.home + 0.5, bad, grid=0.004)
    assert exc.value.status == "ErrorExecutionTimeCalculation"


def test_an_iteration_limit_ipopt_cannot_take_is_refused_before_the_solve(tmp_path, robot):
    with pytest.raises(InputError, match=r"optimize\.max_iter must be an integer from 1"):
        build_seam_nlp(robot, 10, max_iter=10**20)
    with pytest.raises(InputError):
        build_seam_nlp(robot, 10, max_iter=0)
    with pytest.raises(InputError, match=r"optimize\.tol"):
        build_seam_nlp(robot, 10, tol=-1.0)
    with pytest.raises(InputError, match=r"optimize\.tol = 1e-300 is below 1e-14"):
        build_seam_nlp(robot, 10, tol=1e-300)
    build_seam_nlp(robot, 10, max_iter=MAX_SOLVER_ITERATIONS)
    with pytest.raises(TaskFileError, match=r"optimize\.max_iter.*MAX_SOLVER_ITERATIONS"):
        load_task(_task_file(tmp_path, extra="[optimize]\nmax_iter = 100000000000000000000\n"))


def test_a_too_coarse_step_is_reported_as_such_with_a_step_that_works(tmp_path):
    task = load_task(_task_file(tmp_path, step="0.2"))
    with pytest.raises(Infeasible, match="too coarse") as exc:
        seam_plan_of(task)
    msg = str(exc.value)
    assert "discontinuity" not in msg
    step = float(re.search(r"use step <= (\S+) m", msg).group(1))
    assert step < 0.2
    finer = load_task(_task_file(tmp_path, step=f"{step:g}"))
    plan = seam_plan_of(finer)
    jumps = np.abs(np.diff(plan.path.q, axis=0)).max()
    assert plan.path.ok and jumps <= MAX_JUMP


def test_a_real_flip_stays_a_discontinuity():
    # a vertical seam through the wrist singularity of the elbow-up branches (forearm along x0
    # at z = 0.3), samples straddling it: q4 flips by 180 deg whatever the step
    task = with_seam(bundled("seam_line"), [[0.8, 0.0, 0.201], [0.8, 0.0, 0.401]])
    report = seed_branches(task.robot, task.samples(), task.timing.home)
    s = report.get("front-up-noflip")
    assert s.reason == "discontinuity" and "not the step" in s.detail and s.max_step is None


# ------------------------------------------------------------------ the errors
@pytest.mark.parametrize(
    "err",
    [
        RobotFileError("r.toml", "joint[1].effort", "must be > 0"),
        TaskFileError(None, "seam.speed", "must be > 0"),
        EulerSingularity(1e-9, 1e-6),
        LimitViolation("torque of q2", quantity="torque", joint=1, ratio=3.0),
        Infeasible("too fast", joint=2, sample=5, feasible=0.2),
        Unreachable("far", distance=0.1, sample=3),
        SolverFailed("ruckig", status="ErrorTrajectoryDuration"),
    ],
    ids=lambda e: type(e).__name__,
)
def test_errors_survive_pickling_with_their_attributes(err):
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err) and back.__dict__ == err.__dict__
