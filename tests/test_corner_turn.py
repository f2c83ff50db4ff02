"""Issue 23, item 3: torch angles on a polyline that stops at its corners.

The torch comes to rest at the corner, turns there from the incoming leg's frame to the outgoing
one's (the TCP held at the corner), and goes on; the arc stays on, or goes off for the turn with
``[process] corner_arc = "off"``. Measured from ``trajectory.csv`` by the FK of ``tests/_fk.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from tests._export_reader import krl_ops
from tests._fk import mdh_fk, read, tool

from weldopt.runs.plan import run_plan
from weldopt.taskfile import load_task

KR10_L = """robot = "kuka_kr10r1420"
[seam]
points = [[0.85, -0.15, 0.45], [0.85, 0.1, 0.45], [0.7, 0.1, 0.45]]
work_angle_deg = 40.0
travel_angle_deg = 10.0
speed_cm_min = 40.0
step = 0.002
[tool]
translation = [0.131, 0.0, 0.325]
euler_zyx_deg = [0.0, 22, 0.0]
[workpiece]
point = [0.85, 0.0, 0.45]
normal = [0.0, 0.0, 1.0]
size = [0.4, 0.5]
{process}"""

CORNER = np.array([0.85, 0.1, 0.45])
N = np.array([0.0, 0.0, 1.0])


def _angles(T: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = T[:, :3, 2]
    b = np.cross(N, t)
    down = -(a @ N)
    return (
        np.degrees(np.arctan2(np.einsum("ij,ij->i", a, b), down)),
        np.degrees(np.arctan2(np.einsum("ij,ij->i", a, t), down)),
    )


@pytest.fixture(scope="module", params=["on", "off"])
def stopped(request, tmp_path_factory):
    d = tmp_path_factory.mktemp("corner")
    process = "" if request.param == "on" else '[process]\ncorner_arc = "off"\n'
    (d / "task.toml").write_text(KR10_L.format(process=process))
    out = run_plan(load_task(d / "task.toml"), d / "plan")
    tr = read(d / "plan")
    T = mdh_fk("kuka_kr10r1420", tr["q"], tool([0.131, 0.0, 0.325], 22.0))
    return request.param, out, tr, T, d / "plan"


def test_the_torch_turns_at_rest_at_the_corner(stopped):
    mode, out, tr, T, _ = stopped
    assert out.verification.ok and out.result.seams[0].weld.ok
    P = T[:, :3, 3]
    at = np.linalg.norm(P - CORNER, axis=1) < 1e-7  # the TCP held at the corner
    assert at.any()
    k0, k1 = np.flatnonzero(at)[[0, -1]]
    assert np.all(at[k0 : k1 + 1])  # one stay
    R = T[k0 : k1 + 1, :3, :3]
    turn = np.degrees(np.arccos(np.clip((np.trace(R[0].T @ R[-1]) - 1) / 2, -1, 1)))
    assert turn == pytest.approx(90.0, abs=0.05)  # the legs' frames differ by the corner's turn
    # rest to rest: the wrist starts and ends the turn at rest
    qd = np.gradient(tr["q"][k0 : k1 + 1], tr["t"][1] - tr["t"][0], axis=0)
    assert np.abs(qd[[0, -1]]).max() < 1e-3 and np.abs(qd).max() > 0.05
    # the angles are nominal on both legs, up to the corner
    rows = np.flatnonzero(tr["arc"] & ~at)
    first = rows[P[rows, 1] < 0.1 - 1e-6]
    second = rows[P[rows, 0] < 0.85 - 1e-6]
    for m, t in ((first, [0.0, 1.0, 0.0]), (second, [-1.0, 0.0, 0.0])):
        work, travel = _angles(T[m], np.tile(t, (len(m), 1)))
        assert np.max(np.abs(work - 40.0)) < 0.05 and np.max(np.abs(travel - 10.0)) < 0.05
    # the arc through the turn: on, or off with the gas on
    moving = np.abs(qd).max(axis=1) > 1e-6
    inside = np.arange(k0, k1 + 1)[moving][2:-2]  # the rests at its ends switch the arc
    if mode == "on":
        assert tr["arc"][inside].all()
    else:
        assert not tr["arc"][inside].any()
    kinds = [s["kind"] for s in out.report["timing"]["segments"]]
    assert kinds.count("turn") == 1


def test_a_stopped_corner_exports_with_the_arc_as_planned(stopped, tmp_path):
    from weldopt.cli import main

    mode, out, _, _, folder = stopped
    assert main(["export", str(folder), "--to", "krl"]) == 0
    ops = krl_ops(folder / "export", 1, 2)
    arc = [op[2] for op in ops if op[0] == "set" and op[1] == "arc"]
    assert arc == ([True, False] if mode == "on" else [True, False, True, False])
