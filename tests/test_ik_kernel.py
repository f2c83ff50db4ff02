"""The SX iteration kernels of the iterative IK: their FK is the robot's, their solves are the
solver's own path's (kept as the fallback), on the bundled arms, a URDF arm and a TCP."""

from __future__ import annotations

import math
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from _fk import mdh_fk
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import weldopt
from weldopt.kinematics import ik_iterative, ik_kernel

DATA = Path(__file__).parent / "data"
BUNDLED = ["simsys6", "abb_irb1600_6_120", "fanuc_m10ia", "kuka_kr10r1420"]


def _tool() -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(0.4), math.sin(0.4)
    T[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    T[:3, 3] = [0.01, 0.03, 0.25]
    return T


ROBOTS = {name: weldopt.load_robot(name) for name in BUNDLED}


def _urdf_robot() -> weldopt.Robot:
    """The ROS-Industrial KR 10 URDF (fitted MDH rows, a flange offset), with efforts given."""
    folder = Path(tempfile.mkdtemp())
    path = folder / "kr10.urdf"
    shutil.copy(DATA / "kuka_kr10r1420.urdf", path)
    (folder / "kr10.urdf.toml").write_text(
        "[limits]\neffort = [800, 800, 400, 100, 100, 50]\n[tool]\ntranslation = [0, 0.02, 0.2]\n"
    )
    return weldopt.load_robot(path)


ROBOTS["kuka_urdf"] = _urdf_robot()
ROBOTS["simsys6_tool"] = ROBOTS["simsys6"].with_tool(_tool())
CASES = [(name, "flange") for name in ROBOTS] + [
    ("simsys6_tool", "tcp"),
    ("kuka_kr10r1420", "tcp"),
    ("kuka_urdf", "tcp"),
]


@contextmanager
def python_path():
    """The solver without its kernels: the pure-Python path (Pinocchio, LAPACK, SVD)."""
    saved = ik_iterative._kernels
    ik_iterative._kernels = lambda robot, frame: None
    try:
        yield
    finally:
        ik_iterative._kernels = saved


def _kernel_errors(robot, frame, q, T):
    """The fast kernel's (position, rotation) errors of ``q`` against the target ``T``."""
    k = ik_kernel.iteration_kernels(robot, frame)
    assert k is not None
    k.a[:] = 0.0
    k.a[ik_kernel.Q : ik_kernel.Q + 6] = q
    p = k.params
    p[:] = 0.0
    p[ik_kernel.TARGET : ik_kernel.TARGET + 16] = T.ravel()
    p[ik_kernel.TOL] = 1.0
    p[ik_kernel.MAX_STEP] = math.inf
    k.calls[0][0]()
    return k.b[ik_kernel.DP], k.b[ik_kernel.ANG]


@pytest.mark.parametrize(("name", "frame"), CASES)
def test_the_kernel_fk_is_pinocchios_to_round_off(name, frame):
    """The kernel's errors against Pinocchio's pose of the same q vanish to ~1e-15 (position
    [m] and rotation angle [rad]), and against the FK written in _fk.py for the robot files."""
    robot = ROBOTS[name]
    rng = np.random.default_rng(5)
    lim = robot.limits
    qs = rng.uniform(lim.position_lower, lim.position_upper, (300, 6))
    worst = 0.0
    for q in qs:
        dp, ang = _kernel_errors(robot, frame, q, robot.fk(q, frame))
        worst = max(worst, dp, ang)
    assert worst < 4e-15, worst
    if name in BUNDLED:
        tool = np.eye(4) if frame == "flange" else np.asarray(robot.T_6_tcp)
        ref = mdh_fk(name, qs[:50], tool)
        for q, T in zip(qs[:50], ref, strict=True):
            dp, ang = _kernel_errors(robot, frame, q, T)
            assert max(dp, ang) < 1e-14


def test_a_model_whose_fk_is_not_its_rows_gets_no_kernel():
    robot = ROBOTS["simsys6"]

    class Shifted:
        rows = robot.rows
        limits = robot.limits
        T_6_tcp = robot.T_6_tcp

        def pose_jacobian_function(self, frame="flange"):
            f = robot.pose_jacobian_function(frame)

            def g(q):
                F, J = f(q)
                F = F.copy()
                F[0, 3] += 1e-3
                return F, J

            return g

    assert ik_kernel.iteration_kernels(Shifted(), "flange") is None
    assert ik_kernel.iteration_kernels(object(), "flange") is None


def _same(a, b, name):
    assert (a.status, a.iterations, a.converged) == (b.status, b.iterations, b.converged), (
        name,
        a.status,
        a.iterations,
        b.status,
        b.iterations,
    )
    if not a.converged and a.iterations >= 20:
        # a long run that does not converge (Newton wandering near the wrist singularity)
        # amplifies the round-off by which the two paths' steps differ (~1e-13 a step): its
        # iterates drift apart (6e-8 rad after 60 steps, found by hypothesis); only how and
        # when it ends must agree
        return
    np.testing.assert_allclose(a.q, b.q, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(a.history, b.history, rtol=1e-6, atol=1e-13)
    assert a.within_limits == b.within_limits
    assert abs(a.residual - b.residual) <= 1e-13 + 1e-6 * b.residual


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    case=st.sampled_from(CASES),
    seed=st.integers(0, 2**31 - 1),
    method=st.sampled_from(["dls", "newton"]),
    spread=st.sampled_from([0.05, 0.3, 1.0]),
    near_wrist=st.booleans(),
)
def test_property_the_kernels_agree_with_the_python_path_and_converge(
    case, seed, method, spread, near_wrist
):
    """Same status and iterations as the pure-Python path from random starts, the same iterate
    to 1e-9; a converged solve's q reproduces the target through Pinocchio's FK."""
    name, frame = case
    robot = ROBOTS[name]
    rng = np.random.default_rng(seed)
    lim = robot.limits
    q_goal = rng.uniform(lim.position_lower, lim.position_upper) * 0.9
    if near_wrist:  # DLS damps there; Newton's Jacobian is near singular
        q_goal[4] = rng.choice([-1.0, 1.0]) * rng.uniform(0.002, 0.08)
    T = robot.fk(q_goal, frame)
    R = T[:3, :3]
    assume(math.hypot(R[0, 0], R[1, 0]) > 0.05)  # away from the Euler singularity
    q0 = q_goal + rng.uniform(-spread, spread, 6)
    res = robot.ik_iterative(T, q0, method=method, frame=frame, max_iter=60)
    with python_path():
        ref = robot.ik_iterative(T, q0, method=method, frame=frame, max_iter=60)
    _same(res, ref, name)
    if res.converged:
        F = robot.fk(res.q, frame)
        assert np.linalg.norm(F[:3, 3] - T[:3, 3]) < 1e-10
        assert np.abs(F[:3, :3] - T[:3, :3]).max() < 2e-10
        if name in BUNDLED:  # and through the FK written in the test
            tool = np.eye(4) if frame == "flange" else np.asarray(robot.T_6_tcp)
            G = mdh_fk(name, np.asarray(res.q)[None], tool)[0]
            assert np.abs(G - T).max() < 1e-9


@pytest.mark.parametrize(
    "options",
    [
        {"max_iter": 0},
        {"max_iter": 1},
        {"max_iter": 2, "method": "newton"},
        {"max_step": None},
        {"max_step": 1e-15},  # every step shorter than step_tol: stalled at once
        {"step_tol": 10.0},
        {"tol": 1e-3},
        {"damping": 0.5, "singular_threshold": 0.2},
    ],
)
def test_options_give_the_python_paths_results(options):
    robot = ROBOTS["simsys6"]
    q = np.array([0.4, -0.9, 0.6, -0.5, 0.8, 1.2])
    T = robot.fk(q)
    for q0 in (q + 0.2, q - 0.3, np.array([0.3, -0.5, 0.4, 0.0, 0.0, 0.0])):
        res = robot.ik_iterative(T, q0, **options)
        with python_path():
            ref = robot.ik_iterative(T, q0, **options)
        _same(res, ref, str(options))


def test_singular_stalled_and_euler_statuses_are_the_python_paths():
    robot = ROBOTS["simsys6"]
    # Newton at an exactly singular wrist: "singular" at once, as the Python path says
    q0 = np.array([0.3, -0.5, 0.4, 0.0, 0.0, 0.0])
    T = robot.fk(np.array([0.3, -0.5, 0.4, 0.4, 0.3, -0.2]))
    for method in ("newton", "dls"):
        res = robot.ik_iterative(T, q0, method=method, max_iter=200)
        with python_path():
            ref = robot.ik_iterative(T, q0, method=method, max_iter=200)
        _same(res, ref, method)
    assert robot.ik_iterative(T, q0, method="newton").status == "singular"
    # an unreachable target: the same non-converged end
    T = np.eye(4)
    T[:3, :3] = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    T[:3, 3] = [1.2, 0.3, 0.4]
    for method in ("newton", "dls"):
        res = robot.ik_iterative(T, robot.home, method=method, max_iter=60)
        with python_path():
            ref = robot.ik_iterative(T, robot.home, method=method, max_iter=60)
        _same(res, ref, method)
        assert not res.converged


def test_each_kernel_code_is_exercised():
    """Over starts near the wrist singularity and away from it, the kernels all take their
    steps (the damped ones damped and not), the fast ones hand iterates back, the Newton and
    the convergence kernel see convergence, the damped tail hands an iterate back."""
    robot = ROBOTS["simsys6"]
    k = ik_kernel.iteration_kernels(robot, "flange")
    assert k is not None
    seen = set()
    calls = k.calls

    def counted(kind, side):
        f = calls[kind][side]

        def g():
            f()
            seen.add((kind, int(k.states[1 - side][ik_kernel.CODE])))

        return g

    k.calls = tuple(tuple(counted(kind, side) for side in (0, 1)) for kind in range(len(calls)))
    try:
        rng = np.random.default_rng(11)
        for i in range(60):
            q_goal = rng.uniform(-2.0, 2.0, 6)
            if i % 2:
                q_goal[4] = rng.choice([-1.0, 1.0]) * rng.uniform(1e-4, 0.06)
            T = robot.fk(q_goal)
            if math.hypot(T[0, 0], T[1, 0]) < 0.2:
                continue
            q0 = q_goal + rng.uniform(-0.3, 0.3, 6)
            for method in ("dls", "newton"):
                robot.ik_iterative(T, q0, method=method)
    finally:
        k.calls = calls
    expected = [(0, 0), (0, 1), (1, -1), (1, 0), (2, 0), (2, 3), (3, 1), (3, 3), (4, -1), (4, 0)]
    for code in [*expected, (4, 2)]:
        assert code in seen, (code, sorted(seen))


def test_bad_input_raises_the_same_errors_with_and_without_kernels():
    robot = ROBOTS["simsys6"]
    T = robot.fk(np.full(6, 0.3))
    for args in ((T, [0.0] * 5), (T, [np.nan] * 6), (T * 2.0, robot.home), (T[:3], robot.home)):
        with pytest.raises(weldopt.InputError) as a:
            robot.ik_iterative(*args)
        with python_path(), pytest.raises(weldopt.InputError) as b:
            robot.ik_iterative(*args)
        assert str(a.value) == str(b.value)


def test_each_thread_gets_its_own_kernels_and_state_vectors() -> None:
    """Every kernel call writes its thread's state vectors: two threads never share them.

    (A :class:`~weldopt.Robot` is not to be shared between threads that compute with it: its
    Pinocchio data is a scratch buffer. Its kernels add no sharing of their own.)
    """
    import threading

    robot = ROBOTS["simsys6"]
    mine = ik_kernel.iteration_kernels(robot, "flange")
    assert mine is not None and ik_kernel.iteration_kernels(robot, "flange") is mine
    theirs: list[object] = []
    t = threading.Thread(target=lambda: theirs.append(ik_kernel.iteration_kernels(robot, "flange")))
    t.start()
    t.join()
    other = theirs[0]
    assert other is not None and other is not mine
    assert not any(np.shares_memory(a, b) for a in mine.states for b in other.states)
    assert ik_kernel.iteration_kernels(robot, "flange") is mine  # this thread's, still
