"""Iterative IK through the differential model: convergence near a branch, honest failure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_ik import regular_configurations

from weldopt import EulerSingularity, InputError
from weldopt.core.rotations import euler_zyx_array
from weldopt.kinematics.ik_iterative import ITERATIVE_STATUS, IterativeIKResult


def regular_targets(robot, rng, n):
    """Configurations away from the arm singularities whose flange is away from the Euler one."""
    q = regular_configurations(robot, rng, 10 * n, margin=0.1)
    R = robot.fk(q)[:, :3, :3]
    cos_beta = np.cos(euler_zyx_array(R)[:, 1])
    return q[cos_beta > 0.3][:n]


def check_converged(robot, res: IterativeIKResult, T: np.ndarray, tol: float) -> None:
    assert isinstance(res, IterativeIKResult)
    assert res.converged and res.status == "converged", (res.status, res.residual, res.iterations)
    F = robot.fk(res.q)  # Pinocchio, independent of the result's own residual
    assert np.linalg.norm(F[:3, 3] - T[:3, 3]) < tol
    assert np.abs(F[:3, :3] - T[:3, :3]).max() < 2 * tol
    assert res.residual < tol and res.history[-1] == res.residual
    assert res.history.shape == (res.iterations + 1,)
    assert res.time > 0.0


@pytest.mark.parametrize("method", ["newton", "dls"])
@pytest.mark.parametrize("jacobian", ["analytic", "numeric"])
def test_converges_from_the_nearest_branch_perturbed_by_0_2_rad(robot, jacobian, method):
    rng = np.random.default_rng(31)
    for q in regular_targets(robot, rng, 12):
        T = robot.fk(q)
        q_branch = robot.ik_nearest(T, q, respect_limits=False).q[0]
        q0 = q_branch + 0.2 * rng.choice([-1.0, 1.0], size=6)
        res = robot.ik_iterative(T, q0, jacobian=jacobian, method=method, tol=1e-10)
        check_converged(robot, res, T, 1e-10)
        assert res.iterations <= 30
        assert res.jacobian == jacobian and res.method == method
        np.testing.assert_allclose(res.q, q_branch, atol=1e-7)  # the branch it started near


def test_converges_from_home_to_a_valid_solution(robot):
    q = np.array([0.4, -0.9, 0.6, -0.5, 0.8, 1.2])
    T = robot.fk(q)
    res = robot.ik_iterative(T, robot.home)
    check_converged(robot, res, T, 1e-10)


def test_a_solution_as_start_converges_in_zero_iterations(robot):
    q = np.array([0.4, -0.9, 0.6, -0.5, 0.8, 1.2])
    res = robot.ik_iterative(robot.fk(q), q)
    assert res.converged and res.iterations == 0
    np.testing.assert_array_equal(res.q, q)


@pytest.mark.parametrize("method", ["newton", "dls"])
@pytest.mark.parametrize("jacobian", ["analytic", "numeric"])
def test_reports_non_convergence_on_an_unreachable_target(robot, jacobian, method):
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    T[:3, 3] = [1.2, 0.3, 0.4]  # 1.3 m from the shoulder, reach 0.9 m
    res = robot.ik_iterative(T, robot.home, jacobian=jacobian, method=method, max_iter=60)
    assert not res.converged
    assert res.status in ITERATIVE_STATUS and res.status != "converged"
    F = robot.fk(res.q)
    assert np.linalg.norm(F[:3, 3] - T[:3, 3]) > 0.3  # it cannot be near the target
    assert res.residual > 0.3
    assert np.isfinite(res.q).all()


def test_an_unconverged_run_is_never_reported_converged(robot):
    q = np.array([0.4, -0.9, 0.6, -0.5, 0.8, 1.2])
    T = robot.fk(q)
    res = robot.ik_iterative(T, q + 0.2, max_iter=1)
    assert res.iterations == 1 and not res.converged and res.status == "max_iterations"
    assert res.residual > 1e-10
    zero = robot.ik_iterative(T, q + 0.2, max_iter=0)
    assert zero.iterations == 0 and not zero.converged


def test_newton_stops_at_a_singular_jacobian(robot):
    """At the wrist singularity with a target needing q4 - q6 to change, the Jacobian is exactly
    singular (joint 4 and 6 axes aligned); Newton stops with 'singular', DLS keeps going."""
    q0 = np.array([0.3, -0.5, 0.4, 0.0, 0.0, 0.0])
    q = np.array([0.3, -0.5, 0.4, 0.4, 0.3, -0.2])
    T = robot.fk(q)
    newton = robot.ik_iterative(T, q0, method="newton")
    assert newton.status == "singular" and not newton.converged and newton.iterations == 0
    dls = robot.ik_iterative(T, q0, method="dls", max_iter=200)
    assert dls.converged, (dls.status, dls.residual)


def test_tcp_frame(robot):
    T_tool = np.eye(4)
    T_tool[:3, 3] = [0.0, 0.05, 0.2]
    tooled = robot.with_tool(T_tool)
    q = np.array([0.4, -0.9, 0.6, -0.5, 0.8, 1.2])
    T = tooled.fk(q, "tcp")
    res = tooled.ik_iterative(T, q + 0.1, frame="tcp")
    assert res.converged
    assert np.abs(tooled.fk(res.q, "tcp") - T).max() < 1e-9


def test_target_at_the_euler_singularity_raises(robot):
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # beta = pi/2
    T[:3, 3] = [0.5, 0.1, 0.2]
    with pytest.raises(EulerSingularity):
        robot.ik_iterative(T, robot.home)


@pytest.mark.parametrize(
    "options",
    [
        {"jacobian": "symbolic"},
        {"method": "gauss"},
        {"tol": 0.0},
        {"tol": math.nan},
        {"max_iter": -1},
        {"max_iter": 2.5},
        {"max_step": -1.0},
        {"damping": 0.0},
    ],
)
def test_bad_options_raise_input_error(robot, options):
    T = robot.fk(np.full(6, 0.3))
    with pytest.raises(InputError):
        robot.ik_iterative(T, robot.home, **options)


def test_bad_start_or_target_raises_input_error(robot):
    T = robot.fk(np.full(6, 0.3))
    with pytest.raises(InputError):
        robot.ik_iterative(T, [0.0] * 5)
    with pytest.raises(InputError):
        robot.ik_iterative(T, [np.nan] * 6)
    with pytest.raises(InputError):
        robot.ik_iterative(T * 2.0, robot.home)


# ---- the solver's steps against the course's definition written out here
def _course_iterates(robot, T, q0, k, method, jacobian, damping=0.05, threshold=0.05):
    """``k`` steps of the documented rule: SVD of ``robot.jacobian``, ``e`` from ``operational``."""
    R = T[:3, :3]
    cb = math.hypot(R[0, 0], R[1, 0])
    X_t = np.array(
        [
            *T[:3, 3],
            math.atan2(R[1, 0] / cb, R[0, 0] / cb),
            math.atan2(-R[2, 0], cb),
            math.atan2(R[2, 1] / cb, R[2, 2] / cb),
        ]
    )
    q = np.array(q0, dtype=float)
    out = [q.copy()]
    for _ in range(k):
        e = X_t - robot.operational(q)
        e[3:] = (e[3:] + math.pi) % (2 * math.pi) - math.pi
        U, s, Vt = np.linalg.svd(robot.jacobian(q, method=jacobian))
        if method == "newton":
            gain = 1.0 / s
        else:
            lam2 = 0.0
            if s[-1] < threshold:
                lam2 = damping**2 * (1 - (s[-1] / threshold) ** 2) * min(1.0, np.linalg.norm(e))
            gain = s / (s**2 + lam2)
        dq = Vt.T @ (gain * (U.T @ e))
        n = np.linalg.norm(dq)
        if n > 0.5:
            dq *= 0.5 / n
        q = q + dq
        out.append(q.copy())
    return out


def _near_singular_start(robot, rng):
    q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.8
    if rng.random() < 0.5:  # near the wrist singularity: DLS damps there
        q[4] = rng.choice([-1.0, 1.0]) * rng.uniform(0.005, 0.08)
    return q


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    method=st.sampled_from(["newton", "dls"]),
    jacobian=st.sampled_from(["analytic", "numeric"]),
)
def test_property_each_step_is_the_course_rule(robot, seed, method, jacobian):
    rng = np.random.default_rng(seed)
    q_goal = _near_singular_start(robot, rng)
    T = robot.fk(q_goal)
    R = T[:3, :3]
    assume(math.hypot(R[0, 0], R[1, 0]) > 0.2)  # away from the Euler singularity
    q0 = q_goal + rng.uniform(-0.25, 0.25, 6)
    ref = _course_iterates(robot, T, q0, 3, method, jacobian)
    for k in (1, 2, 3):
        res = robot.ik_iterative(T, q0, method=method, jacobian=jacobian, max_iter=k)
        if res.status == "singular":  # Newton on an (almost) singular J: nothing to compare
            assert method == "newton"
            return
        if res.converged:
            break
        assert res.iterations == k
        np.testing.assert_allclose(res.q, ref[k], rtol=0.0, atol=1e-8, err_msg=f"step {k}")


def test_fast_step_and_svd_step_are_both_exercised_and_agree(robot, monkeypatch):
    """The undamped LU step is taken only where it is the rule's step; else the SVD is (the
    solver's own path, without its SX kernels: tests/test_ik_kernel.py compares the two)."""
    from weldopt.kinematics import ik_iterative

    monkeypatch.setattr(ik_iterative, "_kernels", lambda robot, frame: None)
    rng = np.random.default_rng(3)
    used = {"fast": 0, "svd": 0}
    fast, svd = ik_iterative._fast_step, ik_iterative._svd

    def counting_fast(*a, **k):
        dq = fast(*a, **k)
        used["fast"] += dq is not None
        return dq

    def counting_svd(J):
        used["svd"] += 1
        return svd(J)

    ik_iterative._fast_step, ik_iterative._svd = counting_fast, counting_svd
    try:
        for _ in range(30):
            q_goal = _near_singular_start(robot, rng)
            T = robot.fk(q_goal)
            R = T[:3, :3]
            if math.hypot(R[0, 0], R[1, 0]) < 0.2:
                continue
            q0 = q_goal + rng.uniform(-0.2, 0.2, 6)
            ref = _course_iterates(robot, T, q0, 2, "dls", "analytic")
            res = robot.ik_iterative(T, q0, max_iter=2)
            np.testing.assert_allclose(res.q, ref[2], rtol=0.0, atol=1e-8)
            full = robot.ik_iterative(T, q0)
            check_converged(robot, full, T, 1e-10)
    finally:
        ik_iterative._fast_step, ik_iterative._svd = fast, svd
    assert used["fast"] > 10 and used["svd"] > 10, used
