"""Issue 23, items 2-4: sharp weaves at welders' frequencies, honest messages.

The weaves are measured from ``trajectory.csv`` by the forward kinematics written in
``tests/_fk.py`` (from the robot file's rows), with a crossing counter
written here; the rounded pattern against a sharp zigzag written here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests._fk import mdh_fk, read, tool

from weldopt.core.weave import Weave
from weldopt.errors import Infeasible, TaskFileError
from weldopt.planning.checks.verification import Violation
from weldopt.runs.plan import run_plan
from weldopt.taskfile import load_task

KR10_WEAVE = """robot = "kuka_kr10r1420"
[seam]
points = [[0.85, -0.08, 0.45], [0.85, 0.08, 0.45]]
work_angle_deg = 40.0
travel_angle_deg = 10.0
speed_cm_min = 40.0
step = 0.0001
[seam.weave]
{weave}
[tool]
translation = [0.131, 0.0, 0.325]
euler_zyx_deg = [0.0, 22, 0.0]
[workpiece]
point = [0.85, 0.0, 0.45]
normal = [0.0, 0.0, 1.0]
size = [0.4, 0.5]
"""

WEAVES = {
    "zigzag 3 mm at 1.5 Hz": ('pattern = "zigzag"\namplitude = 0.003\nfrequency = 1.5', 0.003, 1.5),
    "zigzag 2 mm at 3 Hz": ('pattern = "zigzag"\namplitude = 0.002\nfrequency = 3.0', 0.002, 3.0),
    "trapezoid 1.5 mm at 1.5 Hz, dwells": (
        'pattern = "trapezoid"\namplitude = 0.0015\nfrequency = 1.5\n'
        "dwell_left = 0.1\ndwell_right = 0.1\ndwell_center = 0.05",
        0.0015,
        1.5,
    ),
}


def sharp_zigzag(u: np.ndarray, A: float) -> np.ndarray:
    """The triangle wave through 0, +A, 0, -A, 0 over one period (by hand)."""
    u = np.mod(u, 1.0)
    return np.where(u < 0.25, 4 * A * u, np.where(u < 0.75, 2 * A - 4 * A * u, 4 * A * u - 4 * A))


def test_rounded_zigzag_keeps_its_amplitude_and_is_smooth():
    A, f, v = 0.002, 2.0, 0.01
    sharp = Weave("zigzag", A, f, rounding=0.0)
    s = np.linspace(0.0, 3 * v / f, 30001)
    u = s / (v / f)
    np.testing.assert_allclose(sharp.offset(s, v), sharp_zigzag(u, A), atol=1e-15)
    w = Weave("zigzag", A, f)
    y = w.offset(s, v)
    assert np.max(np.abs(y)) == pytest.approx(A, rel=1e-6)  # the amplitude is kept
    dev = np.max(np.abs(y - sharp_zigzag(u, A)))
    assert 0 < dev <= w.rounding_deviation() * (1 + 1e-3)  # the stated deviation holds
    h = s[1] - s[0]
    slope = np.diff(y) / h
    kink = 2 * np.max(np.abs(slope))  # the sharp zigzag's slope jump at a turn
    assert np.max(np.abs(np.diff(slope))) < 0.002 * kink  # no kink: the slope turns gradually
    curv = np.diff(y, 2) / h**2  # bounded (a sharp turn: kink / h) and continuous
    assert np.max(np.abs(curv)) < 1e-3 * kink / h
    assert np.max(np.abs(np.diff(curv))) < 0.002 * np.max(np.abs(curv))
    # a trapezoid's dwells stay at +-A
    t = Weave("trapezoid", A, f, dwell_left=0.1, dwell_right=0.1, dwell_center=0.05)
    yt = t.offset(s, v)
    assert np.sum(np.abs(yt - A) < 1e-12) > 100 and np.sum(np.abs(yt + A) < 1e-12) > 100


def _crossings(y: np.ndarray, t: np.ndarray, level: float) -> np.ndarray:
    out, armed = [], False
    for k in range(len(y) - 1):
        if y[k] < -level:
            armed = True
        if armed and y[k] < level <= y[k + 1]:
            out.append(t[k] + (level - y[k]) * (t[k + 1] - t[k]) / (y[k + 1] - y[k]))
            armed = False
    return np.array(out)


@pytest.fixture(scope="module", params=sorted(WEAVES))
def woven(request, tmp_path_factory):
    table, A, f = WEAVES[request.param]
    d = tmp_path_factory.mktemp("weave")
    (d / "task.toml").write_text(KR10_WEAVE.format(weave=table))
    out = run_plan(load_task(d / "task.toml"), d / "plan")
    return A, f, out, read(d / "plan")


def test_sharp_weaves_run_at_welders_frequencies_on_the_kr10(woven):
    A, f, out, tr = woven
    assert out.verification.ok and out.result.seams[0].weld.ok
    T = mdh_fk("kuka_kr10r1420", tr["q"], tool([0.131, 0.0, 0.325], 22.0))
    rows = np.flatnonzero(tr["arc"])
    P = T[rows, :3, 3]
    keep = (P[:, 1] > -0.08 + 0.01) & (P[:, 1] < 0.08 - 0.01)  # clear of the ramps
    lateral = -(P[keep, 0] - 0.85)  # b = n x t = z x y = -x
    assert 0.5 * (lateral.max() - lateral.min()) == pytest.approx(A, rel=0.03)
    c = _crossings(lateral, tr["t"][rows][keep], 0.5 * A)
    assert (len(c) - 1) / (c[-1] - c[0]) == pytest.approx(f, rel=0.03)
    np.testing.assert_allclose(P[keep, 2], 0.45, atol=1e-6)  # in the plate


def test_the_same_zigzag_with_sharp_turns_is_refused(tmp_path):
    p = tmp_path / "task.toml"
    table = 'pattern = "zigzag"\namplitude = 0.002\nfrequency = 3.0\nrounding = 0.0'
    p.write_text(KR10_WEAVE.format(weave=table))
    from weldopt.runs.plan import plan_task

    with pytest.raises(Infeasible, match="highest feasible frequency"):
        plan_task(load_task(p))


def test_weave_rounding_key(tmp_path):
    p = tmp_path / "task.toml"
    p.write_text(KR10_WEAVE.format(weave='pattern = "zigzag"\namplitude = 0.002\nfrequency = 3.0\nrounding = 0.6'))
    with pytest.raises(TaskFileError, match=r"\[0, 0.5\]") as ei:
        load_task(p)
    assert ei.value.field == "seam.weave.rounding"
    p.write_text(KR10_WEAVE.format(weave="amplitude = 0.002\nfrequency = 3.0\nrounding = 0.2"))
    with pytest.raises(TaskFileError, match="sine has no turns"):
        load_task(p)


def test_a_speed_error_reads_as_a_percentage_against_its_tolerance():
    v = Violation("tcp_speed", -1, 9.7384, 0.00660175, 0.00666667, 8417, 33.668)
    rel = abs(0.00660175 - 0.00666667) / 0.00666667
    text = str(v)
    assert f"{100 * rel:.3g} % under" in text and "(tolerance 0.1 %)" in text
    assert "x its limit" not in text
    assert "x its limit" in str(Violation("velocity", 2, 1.2, 3.0, 2.5, 1, 0.1))


def test_an_export_tolerance_wider_than_the_weave_is_an_error(tmp_path, capsys):
    from weldopt.cli import main

    out = tmp_path / "plan"
    assert main(["plan", "seam_weave", "--out", str(out)]) == 0
    before = sorted(p.name for p in out.iterdir())
    capsys.readouterr()
    assert main(["export", str(out), "--to", "krl", "--tolerance", "0.01"]) == 1
    err = capsys.readouterr().err
    assert "weave" in err and "Traceback" not in err and "--tolerance" in err
    assert sorted(p.name for p in out.iterdir()) == before  # nothing written
    assert main(["export", str(out), "--to", "krl", "--tolerance", "0.0002"]) == 0
    assert Path(out / "export" / "weld.src").exists()
