"""The proof between samples refines before it refuses (issue 23, item 6).

A KR 10 turning its base joint at a constant speed above a flat ring (a triangle mesh around
the base axis: every part keeps its height over it) or through a thin radial wall, sampled so
coarsely that the first motion bound exceeds every distance.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from weldopt import load_robot
from weldopt.planning.cell import proof
from weldopt.planning.cell.bodies import Body, Cell
from weldopt.planning.cell.collision import CollisionFound, build_collision_model, check_motion

DT, OMEGA = 0.05, 2.0  # [s], [rad/s]: 0.1 rad (85 mm at the TCP) per sample


@pytest.fixture(scope="module")
def kr10():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


def _ring(z: float, r0: float = 0.55, r1: float = 1.15, n: int = 90) -> Body:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rim = [np.c_[r * np.cos(a), r * np.sin(a), np.full(n, z)] for r in (r0, r1)]
    faces = [
        f
        for i in range(n)
        for f in ((i, (i + 1) % n, n + i), ((i + 1) % n, n + (i + 1) % n, n + i))
    ]
    return Body("ring", "mesh", np.eye(4), vertices=np.vstack(rim), faces=np.array(faces))


def _lowest_wrist_height(robot) -> float:  # type: ignore[no-untyped-def]
    """Height above frame 0 of the lowest part from the elbow on (a ring far below measures it)."""
    m = build_collision_model(robot, Cell(bodies=(_ring(-3.0),)))
    d = m.distances(robot.home)[0]
    arm = ("base", "link1", "joint1", "link2", "joint2", "link3")
    return min(
        d[p] - 3.0 for p, (a, b) in enumerate(m.pairs) if b >= 0 and m.part_names[a] not in arm
    )


def _turn(robot, n: int = 11, omega: float = OMEGA, dt: float = DT):  # type: ignore[no-untyped-def]
    t = (np.arange(n) - n // 2) * dt
    q = np.tile(np.asarray(robot.home, dtype=float), (n, 1))
    q[:, 0] = omega * t
    qd = np.zeros_like(q)
    qd[:, 0] = omega
    return q, qd


def _old_check_refuses(model, q, qd, dt: float = DT) -> bool:  # type: ignore[no-untyped-def]
    d = model.distances(q)
    return bool(d.min() >= model.margin and (d - model.swept_bounds(qd, dt)).min() < model.margin)


def test_a_motion_the_first_bound_refused_is_proven_clear(kr10) -> None:  # type: ignore[no-untyped-def]
    model = build_collision_model(kr10, Cell(bodies=(_ring(_lowest_wrist_height(kr10) - 0.015),)))
    q, qd = _turn(kr10)
    assert _old_check_refuses(model, q, qd)  # 15 mm away, but may move ~140 mm by the first bound
    c = check_motion(model, q, qd, DT)
    assert c.min_proven_m >= model.margin
    assert c.min_distance_m == pytest.approx(0.015, abs=1e-6)
    # independently: coal's distances on a dense sampling of the Hermite interpolant
    t = np.arange(len(q)) * DT
    dense = CubicHermiteSpline(t, q, qd, axis=0)(np.linspace(t[0], t[-1], 1001))
    assert model.distances(dense).min() >= 0.015 - 1e-6


def test_a_motion_through_a_thin_wall_between_samples_is_refused_naming_the_interval(
    kr10,  # type: ignore[no-untyped-def]
) -> None:
    q, qd = _turn(kr10, omega=3.6, dt=0.1)  # 0.36 rad per sample
    p = kr10.fk(0.5 * (q[5] + q[6]), "tcp")[:3, 3]
    a = np.arctan2(p[1], p[0])  # the wall halfway between samples 5 and 6, across the TCP's path
    T = np.eye(4)
    T[:3, :3] = [[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = T[:3, :3] @ [0.9, 0.0, 1.0]
    wall = Body("wall", "box", T, size=np.array([0.6, 0.004, 0.6]))
    model = build_collision_model(kr10, Cell(bodies=(wall,)))
    assert _old_check_refuses(model, q, qd, 0.1)
    with pytest.raises(
        CollisionFound,
        match=r"^collision in the trajectory between sample 5 and sample 6, 0\.5 of the way",
    ) as exc:
        check_motion(model, q, qd, 0.1)
    assert exc.value.sample == 5
    assert "'wall'" in str(exc.value) and "bisection depth 1" in str(exc.value)


def test_the_refinement_stops_at_its_depth_limit_and_says_so(kr10) -> None:  # type: ignore[no-untyped-def]
    # 0.1 mm over the margin: the bound closes only below dt / 2**11
    model = build_collision_model(kr10, Cell(bodies=(_ring(_lowest_wrist_height(kr10) - 0.0051),)))
    q, qd = _turn(kr10, n=2)
    with pytest.raises(
        CollisionFound,
        match="collision not excluded in the trajectory between sample 0 and sample 1",
    ) as exc:
        check_motion(model, q, qd, DT)
    msg = str(exc.value)
    assert (
        f"after bisecting the interval {proof.MAX_DEPTH} times (the limit: depth {proof.MAX_DEPTH})"
        in msg
    )
    assert "use a smaller timing.dt" in msg


def test_the_refinement_stops_at_its_work_limit(kr10, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(proof, "MAX_CONFIGURATIONS", 10)
    model = build_collision_model(kr10, Cell(bodies=(_ring(_lowest_wrist_height(kr10) - 0.015),)))
    q, qd = _turn(kr10)
    with pytest.raises(
        CollisionFound, match=r"the limit: 10 interpolated configurations per check"
    ):
        check_motion(model, q, qd, DT)


def test_the_common_path_does_not_refine(kr10, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    def boom(*_a, **_k):  # type: ignore[no-untyped-def]
        raise AssertionError("refined")

    monkeypatch.setattr(proof, "refine", boom)
    model = build_collision_model(kr10, Cell(bodies=(_ring(_lowest_wrist_height(kr10) - 0.05),)))
    q, qd = _turn(kr10, omega=0.02)  # slow: proven at the first level
    c = check_motion(model, q, qd, DT)
    assert c.min_proven_m == pytest.approx((model.distances(q) - model.swept_bounds(qd, DT)).min())


def test_hermite_midpoint_matches_scipy() -> None:
    rng = np.random.default_rng(1)
    qa, va, qb, vb = rng.normal(size=(4, 6))
    h = 0.03
    s = CubicHermiteSpline([0.0, h], np.vstack([qa, qb]), np.vstack([va, vb]), axis=0)
    qm, vm = proof.hermite_midpoint(qa, va, qb, vb, h)
    assert np.allclose(qm, s(h / 2)) and np.allclose(vm, s(h / 2, 1))
