"""Dynamics and the closed-loop simulation: physical checks, the stability bound, the CLI."""

from __future__ import annotations

import dataclasses
import json
import sys
import types

import numpy as np
import pytest

from weldopt import JointLimits, Robot
from weldopt.core.trajectory import Trajectory
from weldopt.core.workpiece import PlaneMotion, Workpiece
from weldopt.errors import InputError, LimitViolation, SolverFailed
from weldopt.resources import example_path
from weldopt.simulation.contact import ContactParams
from weldopt.simulation.dynamics import effective_mass, inverse_dynamics
from weldopt.simulation.simulate import SIMULATION_HEADER, SimulationOptions, simulate
from weldopt.simulation.stability import StepTooLarge, semi_implicit_euler_bound, stability_bound
from weldopt.taskfile import load_task

pin = pytest.importorskip("pinocchio")

GAINS = SimulationOptions(kp=np.full(6, 400.0), kd=np.full(6, 40.0))

TRACKING_TCP_TOL = 1e-4
"""Free-motion tracking tolerance at 1 ms [m]: 0.1 mm on a 1 s quintic move of about 0.5 rad."""
TRACKING_JOINT_TOL = 3e-4
"""Free-motion joint tracking tolerance at 1 ms [rad]."""


# --- helpers -------------------------------------------------------------------------------------
def hold(q: np.ndarray, duration: float, dt: float = 0.01) -> Trajectory:
    """Stand still at ``q`` for ``duration`` [s]."""
    K = int(round(duration / dt)) + 1
    return Trajectory(
        t=np.arange(K) * dt,
        q=np.tile(q, (K, 1)),
        qd=np.zeros((K, 6)),
        qdd=np.zeros((K, 6)),
        phase=np.full(K, "weld"),
        arc_on=np.ones(K, bool),
    )


def quintic(
    q0: np.ndarray, dq: np.ndarray, T: float, duration: float, dt: float = 0.004
) -> Trajectory:
    """A rest-to-rest quintic joint move of ``dq`` [rad] in ``T`` [s], held until ``duration``."""
    t = np.arange(0.0, duration + dt / 2, dt)
    s = np.clip(t / T, 0, 1)
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    acc = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return Trajectory(
        t=t,
        q=q0 + pos[:, None] * dq,
        qd=vel[:, None] * dq,
        qdd=acc[:, None] * dq,
        phase=np.full(t.size, "weld"),
        arc_on=np.ones(t.size, bool),
    )


@pytest.fixture(scope="module")
def task():
    return load_task(example_path("seam_contact.toml"))


@pytest.fixture(scope="module")
def press(task):
    """The plate through the TCP at home, facing the torch, and the home configuration."""
    r = task.robot
    q = np.array(r.home)
    T = r.fk(q, "tcp")
    return q, T[:3, 3].copy(), -T[:3, 2].copy()


def plate(point, normal, offset: float = 0.0, motion: PlaneMotion | None = None) -> Workpiece:
    return Workpiece(
        point=point, normal=normal, motion=motion or PlaneMotion("constant", {"value": offset})
    )


def variant(task, **changes):
    changes.setdefault("simulation", GAINS)
    return dataclasses.replace(task, **changes)


def run(task, trajectory: Trajectory, **kwargs):
    """:func:`simulate` on the typed inputs a task holds (robot, plate, contact, options)."""
    return simulate(task.robot, trajectory, task.workpiece, task.contact, task.simulation, **kwargs)


# --- the bundled example -------------------------------------------------------------------------
def test_bundled_contact_example_loads_with_a_nonlinear_law_and_a_driven_plate(task):
    assert task.contact is not None and task.contact.law == "nonlinear"
    assert task.workpiece.motion.kind != "constant"
    offsets = task.workpiece.motion.offset(np.linspace(0, 60, 601))
    assert offsets.max() > 0  # driven into the torch's path
    assert offsets.max() <= 5e-3  # a few millimetres at most
    assert task.simulation.dt == 0.001
    np.testing.assert_allclose(task.seam.waypoints, [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]])


# --- inverse dynamics ----------------------------------------------------------------------------
def test_inverse_dynamics_at_rest_is_gravity_compensation(task, rng, sample_q):
    r = task.robot
    q = sample_q(r, rng, 25, margin=0.1)
    traj = Trajectory(
        t=np.arange(25) * 0.01,
        q=q,
        qd=np.zeros((25, 6)),
        qdd=np.zeros((25, 6)),
        phase=np.full(25, "weld"),
        arc_on=np.zeros(25, bool),
    )
    res = inverse_dynamics(r, traj)
    data = r.model.createData()
    g = np.array([pin.computeGeneralizedGravity(r.model, data, qk) for qk in q])
    np.testing.assert_allclose(res.tau, g, atol=1e-10, rtol=1e-12)
    assert np.abs(g).max() > 10  # the robot file's masses are in the model
    np.testing.assert_array_equal(res.normal_force, 0.0)


def test_inverse_dynamics_with_contact_equals_rnea_with_the_external_force(task, press, rng):
    r = task.robot
    q0, p, n = press
    traj = quintic(q0, rng.uniform(-0.01, 0.01, 6), 0.5, 0.6, dt=0.02)
    wp = plate(p, n, offset=0.02)
    c = ContactParams("linear", 2e4, 300.0)
    res = inverse_dynamics(r, traj, c, wp)
    assert np.all(res.normal_force > 0)
    model, data = r.model, r.model.createData()
    fid = r.frame_id("tcp")
    jid = model.frames[fid].parentJoint
    for k in range(len(traj)):
        pin.framesForwardKinematics(model, data, traj.q[k])
        oMi, oMf = data.oMi[jid], data.oMf[fid]
        f_world = res.normal_force[k] * n
        f_local = oMi.rotation.T @ f_world
        r_local = oMi.actInv(oMf).translation  # TCP in the joint frame
        fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            fext.append(pin.Force.Zero())
        fext[jid] = pin.Force(f_local, np.cross(r_local, f_local))
        tau = pin.rnea(model, data, traj.q[k], traj.qd[k], traj.qdd[k], fext)
        np.testing.assert_allclose(res.tau[k], tau, atol=1e-9)


def test_inverse_dynamics_flags_torque_limits(task, press):
    r = task.robot
    weak = Robot.from_mdh(
        r.rows,
        name="weak",
        links=r.links,
        gravity=r.gravity,
        home=r.home,
        limits=dataclasses.replace(r.limits, effort=np.full(6, 5.0)),
    )
    res = inverse_dynamics(weak, hold(press[0], 0.1))
    assert not res.within_limits
    assert 1 in res.exceeded  # joint 2 holds the arm against gravity
    with pytest.raises(LimitViolation) as info:
        res.check()
    assert info.value.quantity == "effort" and info.value.ratio > 1
    assert inverse_dynamics(r, hold(press[0], 0.1)).check().within_limits


def test_inverse_dynamics_contact_needs_the_workpiece(task, press):
    with pytest.raises(InputError, match="workpiece"):
        inverse_dynamics(task.robot, hold(press[0], 0.1), ContactParams())


def test_effective_mass_is_the_inverse_of_the_tcp_acceleration_per_newton(task, press):
    r = task.robot
    q, _, n = press
    m = float(effective_mass(r, q, n))
    data = r.model.createData()
    J = pin.computeFrameJacobian(r.model, data, q, r.frame_id("tcp"), pin.LOCAL_WORLD_ALIGNED)
    tau0 = pin.computeGeneralizedGravity(r.model, data, q)
    a0 = pin.aba(r.model, data, q, np.zeros(6), tau0)
    a1 = pin.aba(r.model, data, q, np.zeros(6), tau0 + J[:3].T @ n)  # 1 N along n at the TCP
    assert n @ (J[:3] @ (a1 - a0)) == pytest.approx(1.0 / m, rel=1e-9)
    assert 1.0 < m < 100.0


# --- simulation: physical checks -----------------------------------------------------------------
def test_free_motion_tracks_the_plan_within_tolerance(task, robot):
    r = task.robot
    traj = quintic(np.array(r.home), np.array([0.4, -0.3, 0.3, 0.5, -0.4, 0.6]), 1.0, 1.4)
    res = run(variant(task, contact=None), traj)
    assert res.contact is None and any("without contact" in n for n in res.notes)
    assert res.summary["tcp_error_max"] < TRACKING_TCP_TOL
    assert res.summary["joint_error_max"] < TRACKING_JOINT_TOL
    np.testing.assert_array_equal(res.normal_force, 0.0)
    assert res.status == "ok"


def test_tracking_error_is_first_order_in_the_step(task):
    r = task.robot
    traj = quintic(np.array(r.home), np.array([0.4, -0.3, 0.3, 0.5, -0.4, 0.6]), 1.0, 1.2)
    free = variant(task, contact=None)
    e1 = run(free, traj, dt=1e-3).summary["joint_error_max"]
    e2 = run(free, traj, dt=5e-4).summary["joint_error_max"]
    assert 0.4 < e2 / e1 < 0.6


@pytest.mark.parametrize("damping", [0.0, 500.0])
def test_static_press_settles_where_contact_balances_the_controller(task, press, damping):
    r = task.robot
    q, p, n = press
    d, k = 1e-3, 1e5
    tk = variant(task, workpiece=plate(p, n, offset=d), contact=ContactParams("linear", k, damping))
    res = run(tk, hold(q, 1.5))
    x, v, F = res.penetration[-1], res.penetration_rate[-1], res.normal_force[-1]
    assert abs(v) < 1e-9  # settled
    assert np.ptp(res.normal_force[-100:]) < 1e-6
    assert x > 0 and F == pytest.approx(k * x, rel=1e-12)
    # the contact balances the controller: actuator torque + J^T F n = gravity
    qf = res.q[-1]
    data = r.model.createData()
    J = pin.computeFrameJacobian(r.model, data, qf, r.frame_id("tcp"), pin.LOCAL_WORLD_ALIGNED)
    g = pin.computeGeneralizedGravity(r.model, data, qf)
    np.testing.assert_allclose(res.tau[-1] + J[:3].T @ (F * n), g, atol=1e-6 * np.abs(g).max())
    # and the TCP settles where the spring in series with the controller's stiffness says:
    # controller stiffness at the TCP along n is kp * m_eff under computed torque.
    k_ctrl = GAINS.kp[0] * float(effective_mass(r, q, n))
    assert x == pytest.approx(d * k_ctrl / (k_ctrl + k), rel=2e-3)
    assert (p - res.p_tcp[-1]) @ n == pytest.approx(-(d - x), rel=2e-3)


def test_static_press_with_the_nonlinear_law(task, press):
    q, p, n = press
    c = ContactParams("nonlinear", 1e8, 1000.0, 1.5, 1e-4)
    res = run(variant(task, workpiece=plate(p, n, offset=1e-3), contact=c), hold(q, 1.5))
    x, F = res.penetration[-1], res.normal_force[-1]
    assert abs(res.penetration_rate[-1]) < 1e-9
    assert F == pytest.approx(1e8 * x**1.5, rel=1e-12)
    assert 0 < x < 1e-3


def test_plane_withdrawn_beyond_the_torch_gives_no_force(task, press):
    q, p, n = press
    traj = quintic(q, np.array([0.05, -0.05, 0.05, 0.1, -0.1, 0.1]), 0.5, 0.7)
    withdrawn = variant(
        task, workpiece=plate(p, n, offset=-0.02), contact=ContactParams("linear", 1e5, 500.0)
    )
    res = run(withdrawn, traj)
    np.testing.assert_array_equal(res.normal_force, 0.0)
    assert res.penetration.max() < 0
    free = run(dataclasses.replace(withdrawn, contact=None), traj)
    np.testing.assert_array_equal(res.q, free.q)
    np.testing.assert_array_equal(res.tau, free.tau)


def test_driven_plate_pushes_the_torch_back(task, press):
    q, p, n = press
    motion = PlaneMotion("ramp", {"start": -1e-3, "end": 2e-3, "t0": 0.2, "t1": 0.8})
    tk = variant(
        task, workpiece=plate(p, n, motion=motion), contact=ContactParams("linear", 1e5, 500.0)
    )
    res = run(tk, hold(q, 1.2))
    before = res.t < 0.395
    assert np.all(res.normal_force[before] == 0)
    assert res.summary["first_contact_t"] == pytest.approx(0.4, abs=0.01)
    assert res.normal_force[-1] > 0
    assert (
        res.summary["penetration_max"] < 2e-3
    )  # the controller yields: less than the plate's travel
    np.testing.assert_allclose(res.plane_offset, motion.offset(res.t))


def test_recorded_penetration_rate_is_the_time_derivative_of_the_penetration(task, press):
    # the TCP moving (a quintic joint move) and the plate moving (a sine), no contact
    q, p, n = press
    motion = PlaneMotion(
        "sine", {"mean": -0.05, "amplitude": 0.002, "frequency": 0.7, "phase": 0.3}
    )
    tk = variant(task, workpiece=plate(p, n, motion=motion), contact=None)
    res = run(tk, quintic(q, np.full(6, 0.05), 0.6, 0.8))
    fd = np.gradient(res.penetration, res.t)
    rate = res.penetration_rate
    assert np.abs(rate).max() > 1e-2
    assert np.abs(fd - rate)[1:-1].max() < 1e-2 * np.abs(rate).max()  # O(dt) of the integrator


# --- the stability bound -------------------------------------------------------------------------
def test_semi_implicit_euler_bound_formula():
    assert semi_implicit_euler_bound(100.0, 0.0) == pytest.approx(2 / 10)
    w2, c = 4e4, 30.0
    h = semi_implicit_euler_bound(w2, c)
    assert w2 * h * h + 2 * c * h == pytest.approx(4.0)
    assert semi_implicit_euler_bound(0.0, 0.0) == np.inf


def test_bound_is_where_the_linearised_step_loses_stability(task, press):
    """Spectral radius of one semi-implicit Euler step of the linearised closed loop in contact."""
    r = task.robot
    q, p, n = press
    c = ContactParams("linear", 1e6, 0.0)
    kp, kd = 400.0, 40.0
    bound = stability_bound(r, hold(q, 0.5), c, plate(p, n, 1e-3), kp, kd)
    data = r.model.createData()
    J = pin.computeFrameJacobian(r.model, data, q, r.frame_id("tcp"), pin.LOCAL_WORLD_ALIGNED)
    Jn = n @ J[:3]
    Minv = pin.computeMinverse(r.model, data, q)
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    AK = kp * np.eye(6) + c.k * Minv @ np.outer(Jn, Jn)  # qdd = -AK dq - AC dqd
    AC = kd * np.eye(6)
    eye = np.eye(6)

    def radius(h):
        step = np.block([[eye - h * h * AK, h * (eye - h * AC)], [-h * AK, eye - h * AC]])
        return np.max(np.abs(np.linalg.eigvals(step)))

    assert radius(0.99 * bound.dt_max) < 1.0 < radius(1.01 * bound.dt_max)


def test_simulation_is_stable_below_the_bound_and_not_above(task, press):
    q, p, n = press
    tk = variant(task, workpiece=plate(p, n, 1e-3), contact=ContactParams("linear", 1e6, 0.0))
    traj = hold(q, 3.0)
    dt_max = stability_bound(task.robot, traj, tk.contact, tk.workpiece, GAINS.kp, GAINS.kd).dt_max
    below = run(tk, traj, dt=0.95 * dt_max).normal_force
    above = run(tk, traj, dt=1.05 * dt_max, check_stability=False).normal_force
    assert np.std(below[-len(below) // 4 :]) < 1e-6
    assert np.std(above[-len(above) // 4 :]) > 1.0


def test_too_large_a_step_for_the_contact_stiffness_is_rejected(task, press):
    q, p, n = press
    tk = variant(task, workpiece=plate(p, n, 1e-3), contact=ContactParams("linear", 1e9, 100.0))
    with pytest.raises(StepTooLarge) as info:
        run(tk, hold(q, 0.2))
    err = info.value
    assert isinstance(err, InputError)
    assert err.dt == 1e-3 and err.bound.dt_max < 1e-3
    assert err.bound.m_eff > 0 and err.bound.k_eff == 1e9
    msg = str(err)
    assert "contact stiffness" in msg and "stable only for dt <" in msg and "m_eff" in msg


def test_bundled_example_step_is_within_its_bound(task):
    """Holding at the seam start while the example's plate is driven into the torch."""
    r = task.robot
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = task.orientation, task.seam.waypoints[0]
    q = r.ik_nearest(T, r.home, frame="tcp").q[0]
    b = stability_bound(
        r,
        hold(q, 40.0, dt=0.1),
        task.contact,
        task.workpiece,
        task.simulation.kp,
        task.simulation.kd,
    )
    assert b.contact_expected and b.k_eff > 0
    assert b.x_ref == pytest.approx(task.workpiece.motion.offset(20.0))
    assert task.simulation.dt < b.dt_max < 10 * task.simulation.dt
    far = stability_bound(
        r,
        hold(np.array(r.home), 0.1),
        task.contact,
        task.workpiece,
        task.simulation.kp,
        task.simulation.kd,
    )
    assert (
        not far.contact_expected and far.k_eff == 0
    )  # home is far from the plate: controller bound


def test_nonlinear_bound_uses_the_tangent_stiffness_at_the_planned_penetration(task, press):
    q, p, n = press
    c = ContactParams("nonlinear", 1e8, 1000.0, 1.5, 1e-4)
    b = stability_bound(task.robot, hold(q, 0.1), c, plate(p, n, 2e-3), 400.0, 40.0)
    assert b.x_ref == pytest.approx(2e-3)
    assert b.k_eff == pytest.approx(1.5e8 * (2e-3) ** 0.5)
    assert b.omega == pytest.approx(np.sqrt(b.k_eff / b.m_eff + 400.0))


def test_divergence_is_reported_not_returned(task, press):
    q = press[0]
    stiff = SimulationOptions(kp=np.full(6, 1e6), kd=np.full(6, 10.0))
    with pytest.raises(SolverFailed) as info:
        run(
            dataclasses.replace(task, contact=None, simulation=stiff),
            hold(q, 1.0),
            dt=0.01,
            check_stability=False,
        )
    assert info.value.status == "diverged"


# --- bad parameters ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, kwargs, words",
    [
        ({"simulation": SimulationOptions(kp=np.full(6, -1.0))}, {}, "kp"),
        ({"simulation": SimulationOptions(kd=np.zeros(6))}, {}, "kd"),
        ({"simulation": SimulationOptions(integrator="rk4")}, {}, "integrator"),
        ({}, {"dt": -1e-3}, "dt"),
        ({}, {"dt": float("nan")}, "dt"),
        ({}, {"dt": 10.0}, "longer"),
        ({}, {"t_end": 5.0}, "t_end"),
        ({}, {"t_start": -1.0}, "t_start"),
        ({}, {"q0": np.zeros(5)}, "q0"),
    ],
)
def test_bad_simulation_parameters_are_rejected(task, press, changes, kwargs, words):
    q, p, n = press
    base = variant(task, workpiece=plate(p, n, -1e-3))
    with pytest.raises(InputError, match=words):
        run(dataclasses.replace(base, **changes), hold(q, 0.3), **kwargs)


# --- result, CSV and report ----------------------------------------------------------------------
def test_result_csv_and_report(task, press, tmp_path):
    from weldopt._io import read_csv

    q, p, n = press
    tk = variant(
        task, workpiece=plate(p, n, 5e-4), contact=ContactParams("nonlinear", 1e8, 1e3, 1.5, 1e-4)
    )
    res = run(tk, hold(q, 0.3), t_start=0.1)
    assert res.t[0] == pytest.approx(0.1) and res.steps == 201
    path = res.write_csv(tmp_path / "simulation.csv")
    c = read_csv(path)
    assert list(c) == SIMULATION_HEADER
    assert SIMULATION_HEADER[:7] == ["t", "q1", "q2", "q3", "q4", "q5", "q6"]
    np.testing.assert_allclose(c["normal_force"], res.normal_force)
    np.testing.assert_allclose(c["tau6"], res.tau[:, 5])
    rep = json.loads(json.dumps(res.report(), allow_nan=False))
    assert rep["contact"] == {
        "law": "nonlinear",
        "k": 1e8,
        "b": 1e3,
        "exponent": 1.5,
        "x_full": 1e-4,
    }
    assert rep["integrator"] == "semi-implicit-euler" and rep["dt"] == 1e-3
    assert rep["summary"]["normal_force_max"] > 0
    assert res.realtime_factor > 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.status = "x"  # type: ignore[misc]
    with pytest.raises(ValueError):
        res.q[0, 0] = 1.0
    free = run(dataclasses.replace(tk, contact=None), hold(q, 0.1))
    assert free.report()["contact"]["law"] == "none"


def test_torque_limit_exceedance_sets_the_status(task, press):
    r = task.robot
    q, p, n = press
    weak = Robot.from_mdh(
        r.rows,
        name="weak",
        links=r.links,
        gravity=r.gravity,
        home=r.home,
        limits=JointLimits(
            r.limits.position_lower,
            r.limits.position_upper,
            r.limits.velocity,
            r.limits.acceleration,
            r.limits.jerk,
            np.full(6, 5.0),
        ),
    )
    res = run(variant(task, robot=weak, workpiece=plate(p, n, -1e-3)), hold(q, 0.1))
    assert res.status == "torque_limit_exceeded" and 2 in res.summary["torque_limit_exceeded"]
    clipped = run(
        variant(task, robot=weak, workpiece=plate(p, n, -1e-3)), hold(q, 0.1), clip_torque=True
    )
    assert np.all(np.abs(clipped.tau) <= 5.0 + 1e-12)


# --- CLI -----------------------------------------------------------------------------------
def _write_plan(folder, task_file, traj):
    from _plan_folders import write_plan

    write_plan(folder, task_file, traj)


def _short_task(tmp_path, press, with_contact=True):
    """A task file whose plate, through the TCP at home, is pushed 1 mm into the torch."""
    q, p, n = press
    src = example_path("seam_contact.toml").read_text()
    head = src[: src.index("[workpiece]")]
    text = head + (
        f"[workpiece]\npoint = {p.tolist()}\nnormal = {(n / np.linalg.norm(n)).tolist()}\n"
        "[workpiece.motion]\ntype = 'ramp'\nstart = -0.001\nend = 0.001\nt0 = 0.1\nt1 = 0.3\n"
        "[simulation]\nkp = 400.0\nkd = 40.0\n"
    )
    if with_contact:
        text += "[contact]\nlaw = 'nonlinear'\nk = 1e8\nb = 1000.0\nexponent = 1.5\nx_full = 1e-4\n"
    f = tmp_path / ("press.toml" if with_contact else "free.toml")
    f.write_text(text)
    return f


def test_cli_simulates_a_plan_folder(tmp_path, press, capsys):
    from weldopt.cli import main

    task_file = _short_task(tmp_path, press)
    out = tmp_path / "out"
    _write_plan(out, task_file, hold(press[0], 0.5, dt=0.004))
    assert main(["simulate", "--out", str(out), "--plot"]) == 0
    c = (out / "simulation.csv").read_text().splitlines()
    assert c[0].split(",") == SIMULATION_HEADER
    # 501 steps of 1 ms, a row every timing.dt = 4 ms (steps 0, 4, ..., 500): 126 rows
    assert len(c) == 1 + 126
    t = np.array([float(r.split(",")[0]) for r in c[1:]])
    np.testing.assert_allclose(np.diff(t), 0.004, rtol=1e-9)
    rep = json.loads((out / "report.json").read_text())
    assert rep["simulation"]["csv_dt_s"] == pytest.approx(0.004)
    assert rep["simulation"]["csv_rows"] == 126
    assert rep["branch"] == "test"  # the plan's report is kept
    sim = rep["simulation"]
    assert sim["contact"]["law"] == "nonlinear" and set(sim["contact"]) == {
        "law",
        "k",
        "b",
        "exponent",
        "x_full",
    }
    assert sim["summary"]["normal_force_max"] > 0
    for name in ("simulation_force.png", "simulation_penetration.png", "simulation_tracking.png"):
        assert (out / name).stat().st_size > 1000
    assert "real-time factor" in capsys.readouterr().out
    # --output-dt 0.001: every integration step again
    assert main(["simulate", "--out", str(out), "--output-dt", "0.001"]) == 0
    assert len((out / "simulation.csv").read_text().splitlines()) == 1 + 501


def test_cli_runs_the_plan_first_when_the_folder_has_none(tmp_path, press, monkeypatch, capsys):
    from weldopt.cli import main

    task_file = _short_task(tmp_path, press, with_contact=False)
    calls = []

    def run_plan(task, out_dir, plot=False, **kwargs):
        calls.append((task.path, plot))
        _write_plan(out_dir, task.path, hold(press[0], 0.2, dt=0.004))

    monkeypatch.setitem(sys.modules, "weldopt.runs.plan", types.SimpleNamespace(run_plan=run_plan))
    out = tmp_path / "fresh"
    assert main(["simulate", str(task_file), "--out", str(out)]) == 0
    assert calls == [(task_file, False)]
    rep = json.loads((out / "report.json").read_text())
    assert rep["simulation"]["contact"]["law"] == "none"
    assert "without contact" in capsys.readouterr().out
    # a second run reuses the plan; another task against that folder is refused
    assert main(["simulate", "--out", str(out)]) == 0 and len(calls) == 1
    other = _short_task(tmp_path, press, with_contact=True)
    assert main(["simulate", str(other), "--out", str(out)]) == 1
    assert "holds a plan of" in capsys.readouterr().err


def test_viewer_replays_the_simulated_motion(tmp_path, press, capsys):
    from weldopt.cli import main
    from weldopt.runs.outputs import load_plan_dir, load_simulated_motion

    task_file = _short_task(tmp_path, press)
    out = tmp_path / "out"
    _write_plan(out, task_file, hold(press[0], 0.5, dt=0.004))
    assert main(["view", str(out), "--simulation", "--html", str(tmp_path / "no.html")]) == 1
    assert "no simulation here" in capsys.readouterr().err
    assert main(["simulate", "--out", str(out)]) == 0
    plan = load_plan_dir(out)
    motion = load_simulated_motion(out, plan.trajectory)
    rows = np.loadtxt(out / "simulation.csv", delimiter=",", skiprows=1)
    t_sim, q_sim = rows[:, 0], rows[:, 1:7]
    # on the plan's 4 ms grid, the replayed motion is the simulated one (every 4th 1 ms row)
    k = np.searchsorted(t_sim, motion.t)
    np.testing.assert_allclose(t_sim[k], motion.t, atol=1e-9)
    np.testing.assert_allclose(motion.q, q_sim[k], atol=1e-12)
    assert np.abs(motion.q - plan.trajectory.q[: len(motion.t)]).max() > 1e-6  # not the plan
    html = tmp_path / "sim.html"
    assert main(["view", str(out), "--simulation", "--html", str(html)]) == 0
    assert html.stat().st_size > 100_000


def test_inverse_dynamics_takes_a_contact_law_or_the_contact_wrench(task, press):
    from weldopt import inverse_dynamics
    from weldopt.simulation.contact import normal_force

    q0, p, n = press
    traj = hold(q0, 0.02, dt=0.004)
    K = len(traj.t)
    # a given force F n on the robot at the TCP: tau = gravity - J_lin^T (F n)
    J = task.robot.geometric_jacobian(q0, "tcp")
    g = pin.computeGeneralizedGravity(task.robot.model, task.robot.model.createData(), q0)
    f = np.tile(25.0 * np.asarray(n) / np.linalg.norm(n), (K, 1))
    res = inverse_dynamics(task.robot, traj, wrench=f)
    np.testing.assert_allclose(res.tau[0], g - J[:3].T @ f[0], atol=1e-9)
    np.testing.assert_allclose(res.normal_force, 25.0, rtol=1e-12)
    w = np.hstack([f, np.tile([0.0, 0.0, 2.0], (K, 1))])  # plus a 2 N m moment about z0
    res6 = inverse_dynamics(task.robot, traj, wrench=w)
    np.testing.assert_allclose(res6.tau[0], g - J.T @ w[0], atol=1e-9)
    with pytest.raises(InputError, match="wrench"):
        inverse_dynamics(task.robot, traj, wrench=np.zeros((K, 4)))
    with pytest.raises(InputError, match="not both"):
        inverse_dynamics(task.robot, traj, task.contact, task.workpiece, wrench=f)
    # the task's contact law on a plate 1 mm into the torch held at q0
    nh = np.asarray(n) / np.linalg.norm(n)
    pressed = Workpiece(point=np.asarray(p) + 0.001 * nh, normal=nh)
    by_law = inverse_dynamics(task.robot, traj, task.contact, pressed)
    x = -pressed.signed_distance(task.robot.fk(traj.q, "tcp")[:, :3, 3], traj.t)
    expected = normal_force(x, pressed.motion.rate(traj.t), task.contact)  # the TCP is at rest
    np.testing.assert_allclose(by_law.normal_force, expected, atol=1e-9)
    assert expected.max() > 1.0  # the plate presses: the law is exercised, not 0 == 0


def test_a_failed_simulation_keeps_the_older_result(tmp_path, press, capsys):
    from _plan_folders import debris, snapshot

    from weldopt.cli import main

    task_file = _short_task(tmp_path, press)
    out = tmp_path / "out"
    _write_plan(out, task_file, hold(press[0], 0.5, dt=0.004))
    assert main(["simulate", "--out", str(out), "--plot"]) == 0
    assert (out / "simulation.csv").exists()
    before = snapshot(out)
    assert main(["simulate", "--out", str(out), "--dt", "0.05"]) == 1  # beyond the stability bound
    err = capsys.readouterr().err
    assert "use dt <=" in err
    assert f"{out} still holds the previous plan and its simulation, unchanged" in err
    assert snapshot(out) == before  # simulation, PNGs and report byte for byte
    assert "simulation" in json.loads((out / "report.json").read_text())
    assert debris(out) == []


def test_a_new_simulation_replaces_the_older_ones_files(tmp_path, press):
    from weldopt.cli import main
    from weldopt.runs.outputs import load_plan_dir, load_simulated_motion

    task_file = _short_task(tmp_path, press)
    out = tmp_path / "out"
    _write_plan(out, task_file, hold(press[0], 0.5, dt=0.004))
    assert main(["simulate", "--out", str(out), "--plot"]) == 0
    assert main(["simulate", "--out", str(out)]) == 0  # no --plot: the older PNGs go
    assert not list(out.glob("simulation_*.png"))
    rep = json.loads((out / "report.json").read_text())
    assert "plots" not in rep["simulation"] and rep["branch"] == "test"
    plan = load_plan_dir(out)  # the manifest matches the files
    assert len(load_simulated_motion(out, plan.trajectory)) > 0
