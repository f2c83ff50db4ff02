"""Task files: the documented keys are accepted, every malformed field is rejected by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from weldopt.errors import TaskFileError, WeldoptError
from weldopt.task import load_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

GOOD = """\
robot = "simsys6"
[seam]
points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]
orientation = [[0,0,1],[1,0,0],[0,1,0]]
speed = 0.01
step = 0.002
"""


def _write(tmp_path: Path, text: str, name: str = "task.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_issue_keys_are_accepted_exactly_as_written(tmp_path):
    task = load_task(_write(tmp_path, GOOD))
    np.testing.assert_array_equal(task.seam.waypoints, [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]])
    np.testing.assert_array_equal(task.orientation, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert task.speed == 0.01 and task.step == 0.002
    # default workpiece: through the seam, facing the torch (normal against the torch axis x0)
    np.testing.assert_array_equal(task.workpiece.normal, [-1, 0, 0])
    assert task.workpiece.signed_distance(np.array([0.6, 0.0, 0.1])) == pytest.approx(0.0)


def test_robot_path_is_relative_to_the_task_file(tmp_path):
    robot_src = Path(__file__).resolve().parents[1] / "robot" / "simsys6.toml"
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "mine.toml").write_text(
        robot_src.read_text().replace('name = "simsys6"', 'name = "mine"')
    )
    task = load_task(_write(tmp_path, GOOD.replace('"simsys6"', '"robots/mine.toml"')))
    assert task.robot.name == "mine"


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_bundled_examples_load(name):
    task = load_task(EXAMPLES / name)
    assert len(task.samples()) >= 2


def test_tool_table_overrides_the_tcp(tmp_path):
    text = GOOD + "[tool]\ntranslation = [0.131, 0.0, 0.325]\neuler_zyx_deg = [0, 22, 0]\n"
    task = load_task(_write(tmp_path, text))
    T = task.robot.T_6_tcp
    c, s = np.cos(np.radians(22)), np.sin(np.radians(22))
    np.testing.assert_allclose(T[:3, :3], [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.131, 0.0, 0.325])
    assert np.linalg.norm(T[:3, 3]) == pytest.approx(0.35, abs=1e-3)


def test_plane_motion_kinds(tmp_path):
    base = GOOD + "[workpiece]\nnormal = [-1, 0, 0]\n[workpiece.motion]\n"
    ramp = load_task(
        _write(tmp_path, base + "type = 'ramp'\nstart = 0.0\nend = 0.004\nt0 = 1.0\nt1 = 3.0\n")
    ).workpiece.motion
    np.testing.assert_allclose(ramp.offset([0.0, 1.0, 2.0, 3.0, 9.0]), [0, 0, 0.002, 0.004, 0.004])
    np.testing.assert_allclose(ramp.rate([0.5, 2.0, 5.0]), [0, 0.002, 0])
    sine = load_task(
        _write(tmp_path, base + "type = 'sine'\namplitude = 0.001\nfrequency = 2.0\n")
    ).workpiece.motion
    t = np.linspace(0, 1, 7)
    np.testing.assert_allclose(sine.offset(t), 0.001 * np.sin(4 * np.pi * t))
    table = load_task(
        _write(tmp_path, base + "type = 'table'\npoints = [[0, 0], [1, 0.002], [2, 0.0]]\n")
    ).workpiece.motion
    np.testing.assert_allclose(table.offset([0.5, 1.5, 4.0]), [0.001, 0.001, 0.0])
    np.testing.assert_allclose(table.rate([0.5, 1.5]), [0.002, -0.002])


BAD = [
    ("unknown top-level key", "colour = 'red'\n" + GOOD, "colour"),
    ("unknown key appended into seam", GOOD + "colour = 'red'\n", "seam.colour"),
    ("unknown seam key", GOOD.replace("step = 0.002", "step = 0.002\nspeeed = 1"), "seam.speeed"),
    ("missing robot", GOOD.replace('robot = "simsys6"\n', ""), "robot"),
    ("unknown robot", GOOD.replace('"simsys6"', '"nosuchbot"'), "robot"),
    ("missing speed", GOOD.replace("speed = 0.01\n", ""), "seam.speed"),
    ("point with two coordinates", GOOD.replace("[0.6, 0.2, 0.1]]", "[0.6, 0.2]]"), "seam.points"),
    (
        "one point",
        GOOD.replace("[[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]", "[[0.6, -0.2, 0.1]]"),
        "seam.points",
    ),
    ("repeated point", GOOD.replace("[0.6, 0.2, 0.1]]", "[0.6, -0.2, 0.1]]"), "seam.points[1]"),
    ("NaN coordinate", GOOD.replace("[0.6, 0.2, 0.1]]", "[0.6, nan, 0.1]]"), "seam.points"),
    (
        "not orthonormal",
        GOOD.replace("[[0,0,1],[1,0,0],[0,1,0]]", "[[0,0,1],[1,0,0],[0,1,0.1]]"),
        "seam.orientation",
    ),
    (
        "reflection",
        GOOD.replace("[[0,0,1],[1,0,0],[0,1,0]]", "[[0,0,1],[1,0,0],[0,-1,0]]"),
        "seam.orientation",
    ),
    (
        "orientation 2x3",
        GOOD.replace("[[0,0,1],[1,0,0],[0,1,0]]", "[[0,0,1],[1,0,0]]"),
        "seam.orientation",
    ),
    ("zero step", GOOD.replace("step = 0.002", "step = 0.0"), "seam.step"),
    ("negative speed", GOOD.replace("speed = 0.01", "speed = -0.01"), "seam.speed"),
    ("string speed", GOOD.replace("speed = 0.01", "speed = 'fast'"), "seam.speed"),
    (
        "points and segments",
        GOOD + "start = [0, 0, 0]\n[[seam.segment]]\ntype='line'\nto=[1,0,0]\n",
        "seam",
    ),
    (
        "bad segment type",
        GOOD.replace("points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]\n", "start = [0.6, 0, 0]\n")
        + "[[seam.segment]]\ntype = 'spline'\nto = [0.6, 0.1, 0]\n",
        "seam.segment[0].type",
    ),
    (
        "collinear arc",
        GOOD.replace("points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]\n", "start = [0.6, 0, 0]\n")
        + "[[seam.segment]]\ntype = 'arc'\nvia = [0.6, 0.1, 0]\nto = [0.6, 0.2, 0]\n",
        "seam.segment[0]",
    ),
    ("bad mode", GOOD + "[optimize]\norientation = 'free'\n", "optimize.orientation"),
    ("bad branch", GOOD + "[optimize]\nbranch = 'left-up'\n", "optimize.branch"),
    (
        "windows in fixed mode",
        GOOD + "[optimize]\nwork_angle_window_deg = 5.0\n",
        "optimize.orientation",
    ),
    ("non-unit normal", GOOD + "[workpiece]\nnormal = [-2, 0, 0]\n", "workpiece.normal"),
    (
        "ramp t1 <= t0",
        GOOD + "[workpiece.motion]\ntype='ramp'\nstart=0.0\nend=0.1\nt0=2.0\nt1=1.0\n",
        "workpiece.motion.t1",
    ),
    ("negative stiffness", GOOD + "[contact]\nk = -10.0\n", "contact.k"),
    ("unknown law", GOOD + "[contact]\nlaw = 'hertz'\n", "contact.law"),
    ("home outside limits", GOOD + "[timing]\nhome = [0, 0, 0, 0, 9, 0]\n", "timing.home"),
    ("bad toml", GOOD + "[seam\n", None),
]


@pytest.mark.parametrize("what,text,field", BAD, ids=[b[0] for b in BAD])
def test_bad_task_file_is_rejected_naming_the_field(tmp_path, what, text, field):
    path = _write(tmp_path, text)
    with pytest.raises(TaskFileError) as info:
        load_task(path)
    err = info.value
    assert isinstance(err, WeldoptError)
    assert err.path == str(path)
    assert str(path) in str(err)
    if field is not None:
        assert err.field == field, str(err)
        assert f"'{field}'" in str(err)


def test_missing_file_is_a_task_error(tmp_path):
    with pytest.raises(TaskFileError, match="file not found"):
        load_task(tmp_path / "nope.toml")
