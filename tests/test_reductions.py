"""The fast forms of the per-point array work give numpy's (and the sequential loops') values bit
for bit: the tall-array reductions, the nearest vertex pairs, the branch following, the chain
rule of the time law (issue 27 item 5: the same study rows and plans, less CPU)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from weldopt.core.reductions import column_max, column_min, cross_rows, row_norms
from weldopt.core.rotations import wrap_angle
from weldopt.planning.timing.nearest import nearest_two


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and (a.tobytes() == b.tobytes() or np.array_equal(a, b, equal_nan=True))


@pytest.mark.parametrize("seed", range(6))
def test_column_max_column_min_and_row_norms_are_numpys(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        K = int(rng.integers(1, 5000))
        x = np.abs(rng.normal(size=(K, int(rng.integers(1, 10))))) * 10.0 ** rng.integers(-30, 30)
        x[rng.random(x.shape) < 0.1] = 0.0
        if seed % 2:
            x[rng.random(x.shape) < 0.01] = np.nan
        if seed % 3 == 0:
            x[rng.random(x.shape) < 0.01] = np.inf
        assert _same(column_max(x), x.max(axis=0))
        assert _same(column_max(x[::2]), x[::2].max(axis=0))  # a strided view too
        y = x - np.median(x[np.isfinite(x)]) if np.isfinite(x).any() else x  # signed: margins
        assert _same(column_min(y), y.min(axis=0))
        assert _same(column_min(y[::2]), y[::2].min(axis=0))
        v = rng.normal(size=(K, 3)) * 10.0 ** rng.integers(-150, 150)
        v[rng.random(v.shape) < 0.1] = rng.choice([0.0, -0.0])
        if seed % 2:
            v[rng.random(v.shape) < 0.01] = np.nan
        with np.errstate(over="ignore", under="ignore"):
            assert _same(row_norms(v), np.linalg.norm(v, axis=1))
            assert _same(row_norms(v[1:] - v[:-1]), np.linalg.norm(v[1:] - v[:-1], axis=1))


@pytest.mark.parametrize("seed", range(4))
def test_cross_rows_is_numpys_cross(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        K = int(rng.integers(1, 5000))
        u, v = (
            rng.normal(size=(K, 3)) * 10.0 ** rng.integers(-100, 100, size=(K, 1)) for _ in "uv"
        )
        u[rng.random(u.shape) < 0.1] = rng.choice([0.0, -0.0])
        v[rng.random(v.shape) < 0.05] = rng.choice([0.0, -0.0, np.inf, -np.inf, np.nan])
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            assert _same(cross_rows(u, v), np.cross(u, v))
            assert _same(cross_rows(u[::2], v[::2]), np.cross(u[::2], v[::2]))  # strided views
            assert cross_rows(u, v).tobytes() == np.cross(u, v).tobytes()  # the zeros' signs too


def _path_points(rng, poly, K, noise):
    n = len(poly)
    u = np.sort(rng.uniform(0, n - 1, K))
    j = np.minimum(u.astype(int), n - 2)
    f = (u - j)[:, None]
    return poly[j] * (1 - f) + poly[j + 1] * f + rng.normal(size=(K, 3)) * noise


@pytest.mark.parametrize("seed", range(4))
def test_nearest_two_gives_the_trees_pairs(seed):
    rng = np.random.default_rng(seed)
    for it in range(25):
        n = int(rng.integers(2, 250))
        if it % 3 == 0:
            poly = np.linspace(rng.normal(size=3), rng.normal(size=3), n)  # evenly spaced line
        elif it % 3 == 1:
            th = np.linspace(0.0, rng.uniform(0.5, 2 * np.pi), n)
            poly = np.c_[np.cos(th), np.sin(th), np.zeros(n)] * rng.uniform(0.01, 1.0)
        else:
            poly = np.cumsum(rng.normal(size=(n, 3)), axis=0) * rng.choice([1e-3, 0.1])
        if n > 4 and it % 4 == 0:
            poly[int(rng.integers(2, n))] = poly[0]  # a vertex met twice
        K = int(rng.integers(1, 8000))
        pts = _path_points(rng, poly, K, rng.choice([0.0, 1e-7, 1e-4, 1e-2]))
        got = np.sort(nearest_two(poly, pts), axis=1)
        want = np.sort(np.asarray(cKDTree(poly).query(pts, k=2)[1]).reshape(K, 2), axis=1)
        assert np.array_equal(got, want)


def test_nearest_two_refuses_non_finite_points_as_the_tree_does():
    poly = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 50)
    pts = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 5000)
    pts[1234, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        nearest_two(poly, pts)


def _follow_sequentially(qb, q0):
    """The rule of weldopt.planning.seam.branches, one branch and one sample at a time."""
    q = np.empty(qb.shape)
    for b in range(qb.shape[1]):
        prev = q0[b]
        q[0, b] = prev
        for k in range(1, qb.shape[0]):
            prev = prev + wrap_angle(qb[k, b] - prev)
            q[k, b] = prev
    return q


def test_the_branches_followed_at_once_are_each_followed_alone():
    from weldopt.planning.seam.branches import _chains

    rng = np.random.default_rng(7)
    for _ in range(20):
        N = int(rng.integers(2, 300))
        steps = rng.normal(scale=rng.choice([1e-3, 0.05, 0.5]), size=(N, 8, 6))
        qb = wrap_angle(rng.normal(size=(1, 8, 6)) * 3.0 + np.cumsum(steps, axis=0))
        qb[rng.random((N, 8)) < 0.01] = np.nan
        q0 = qb[0] + 2.0 * np.pi * rng.integers(-1, 2, size=(8, 6))
        assert _chains(qb, q0).tobytes() == _follow_sequentially(qb, q0).tobytes()


def test_the_chain_rule_in_place_is_the_broadcast_one():
    from weldopt.planning.timing.time_law import PathTimeLaw

    rng = np.random.default_rng(3)

    class Law:  # the parts of a PathTimeLaw that joint_state reads
        def __init__(self, n, K):
            self.st = rng.normal(size=(4, K)) * 10.0 ** rng.integers(-4, 4)
            self.d = [rng.normal(size=(K, n)) * 10.0 ** rng.integers(-4, 4) for _ in range(4)]

        def s_state(self, tau):
            return self.st

        def path(self, s, order):
            return self.d[order].copy()

    for n in (6, 7, 9):
        law = Law(n, int(rng.integers(1, 5000)))
        s, v, a, j = law.st
        q, d1, d2, d3 = law.d
        v_, a_, j_ = v[:, None], a[:, None], j[:, None]
        want = np.stack(
            [q, d1 * v_, d1 * a_ + d2 * v_**2, d1 * j_ + 3.0 * d2 * v_ * a_ + d3 * v_**3]
        )
        got = PathTimeLaw.joint_state_at(law, law.st)  # type: ignore[arg-type]
        assert got.tobytes() == want.tobytes()


def _profile_alone(prof, tau):
    """One ruckig profile at local times (weldopt.planning.timing.time_law's rule, DOF by DOF)."""
    ends = np.cumsum(prof.t)
    starts = ends - prof.t
    k = np.clip(np.searchsorted(ends, tau, side="right"), 0, 6)
    dtau = np.clip(tau - starts[k], 0.0, None)
    jk, ak, vk, pk = prof.j[k], prof.a[k], prof.v[k], prof.p[k]
    pos = pk + dtau * (vk + dtau * (ak / 2.0 + dtau * jk / 6.0))
    vel = vk + dtau * (ak + dtau * jk / 2.0)
    acc = ak + dtau * jk
    jerk = jk.copy()
    done = tau >= ends[-1]
    pos[done], vel[done], acc[done], jerk[done] = prof.target, 0.0, 0.0, 0.0
    return np.stack([pos, vel, acc, jerk])


def test_a_joint_moves_profiles_evaluated_at_once_are_each_evaluated_alone():
    from weldopt.kinematics.robot_file import load_robot
    from weldopt.planning.timing.joint_path import JointPath
    from weldopt.planning.timing.time_law import joint_move, time_path

    robot = load_robot("simsys6")
    rng = np.random.default_rng(5)
    for it in range(30):
        a = robot.home + rng.normal(scale=0.5, size=6)
        b = a + rng.normal(scale=rng.choice([1e-3, 0.3, 1.5]), size=6) * (rng.random(6) < 0.8)
        move = joint_move(a, b, robot.limits, grid=0.004 if it % 2 else None)
        tau = np.r_[np.sort(rng.uniform(-0.01, move.duration + 0.01, 300)), 0.0, move.duration]
        ends = [float(x) for p in move._profiles for x in np.cumsum(p.t)]
        tau = np.r_[tau, ends]  # on the phase boundaries too
        want = np.stack([_profile_alone(p, tau) for p in move._profiles], axis=-1)
        assert move.joint_state(tau).tobytes() == want.tobytes()
    s = np.linspace(0.0, 0.05, 30)
    path = JointPath(s, robot.home + np.outer(s, rng.normal(size=6)))
    law = time_path(path, robot.limits, 0.01)
    tau = np.linspace(-0.1, law.duration + 0.1, 5000)
    assert law._profile.evaluate(tau).tobytes() == _profile_alone(law._profile, tau).tobytes()


def test_the_phase_labels_checked_by_runs_name_every_unknown_one():
    from weldopt.core.trajectory import Trajectory
    from weldopt.errors import InputError

    K = 9
    z = np.zeros((K, 6))
    phase = ["approach"] * 3 + ["welding"] * 2 + ["weld"] * 2 + ["dance", "welding"]
    with pytest.raises(InputError, match=r"unknown phase labels \['dance', 'welding'\]"):
        Trajectory(t=np.arange(K) * 0.004, q=z, qd=z, qdd=z, phase=phase, arc_on=np.zeros(K, bool))
    ok = Trajectory(
        t=np.arange(K) * 0.004, q=z, qd=z, qdd=z, phase=["weld"] * K, arc_on=np.ones(K, bool)
    )
    assert ok.phase.dtype.kind == "U"


def _line_sequentially(robot, q, valid, residual, q_start):
    """The approach line's continuation point by point (weldopt.planning.timing.lines' rule)."""
    from weldopt.planning.timing.lines import CONTINUATION_STEP, IK_TOL

    out = np.empty((len(q), 6))
    prev = q_start
    for k in range(len(q)):
        ok = valid[k]
        if not ok.any():
            return None
        cand = q[k][ok]
        jump = np.abs(cand - prev).max(axis=1)
        i = int(np.argmin(jump))
        if not (jump[i] <= CONTINUATION_STEP and residual[k][ok][i] <= IK_TOL):
            return None
        prev = out[k] = cand[i]
    return out if bool(np.all(robot.limits.within_position(out))) else None


def test_the_line_followed_in_rounds_is_followed_point_by_point():
    from weldopt.kinematics.robot_file import load_robot
    from weldopt.planning.timing.lines import _follow

    robot = load_robot("simsys6")
    rng = np.random.default_rng(11)
    followed = 0
    for it in range(600):
        n = int(rng.integers(1, 40))
        base = robot.home + np.cumsum(rng.normal(scale=rng.choice([1e-3, 0.03]), size=(n, 6)), axis=0)
        spread = rng.normal(scale=rng.choice([0.01, 0.3, 2.0]), size=(n, 8, 6))
        q = base[:, None, :] + spread * (rng.random((1, 8, 1)) < 0.8)
        if it % 5 == 0:
            q[:, 3] = q[:, 1]  # tied branches: the first wins
        valid = rng.random((n, 8)) > rng.choice([0.0, 0.3])
        q[~valid] = np.nan
        residual = np.where(rng.random((n, 8)) < 0.99, 1e-14, 1e-10)
        q0 = base[0] + rng.normal(scale=0.01, size=6)
        want = _line_sequentially(robot, q, valid, residual, q0)
        got = _follow(robot, q, valid, residual, q0)
        assert (want is None) == (got is None)
        if want is not None:
            followed += 1
            assert got.tobytes() == want.tobytes()
    assert followed > 50
