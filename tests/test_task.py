"""Task files: the documented keys are accepted, every malformed field is rejected by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from weldopt import ceilings
from weldopt.core.seam import Seam, discretize, sample_count
from weldopt.errors import InputError, TaskFileError, WeldoptError
from weldopt.taskfile import load_task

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


# ---------------------------------------------------------------- ceilings and unreadable files
LINE_04 = Seam.polyline([[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]])  # the 0.4 m seam of GOOD


def _rejected(path: Path, field: str | None, *words: str) -> TaskFileError:
    with pytest.raises(TaskFileError) as info:
        load_task(path)
    err = info.value
    assert err.path == str(path) and err.field == field, str(err)
    for w in words:
        assert w in str(err), str(err)
    return err


def test_a_25_um_step_on_a_04_m_seam_is_accepted(tmp_path):
    task = load_task(_write(tmp_path, GOOD.replace("step = 0.002", "step = 25e-6")))
    assert len(task.samples()) == 16_001


def test_samples_per_seam_just_below_the_ceiling_are_accepted_just_above_refused(tmp_path):
    n = ceilings.MAX_SAMPLES_PER_SEAM
    below = 0.4 / (n - 1)  # exactly the ceiling: n samples
    assert sample_count(LINE_04, below * (1 + 1e-12)) == n
    task = load_task(
        _write(tmp_path, GOOD.replace("step = 0.002", f"step = {below * (1 + 1e-12)!r}"))
    )
    assert task.step > 0
    above = 0.4 / n  # n + 1 samples
    assert sample_count(LINE_04, above) == n + 1
    err = _rejected(
        _write(tmp_path, GOOD.replace("step = 0.002", f"step = {above!r}"), "above.toml"),
        "seam.step",
        f"{n + 1:,} samples",
        f"{n:,}",
        "MAX_SAMPLES_PER_SEAM",
        "use step >=",
    )
    hint = float(str(err).rsplit(">= ", 1)[1].split()[0])
    assert sample_count(LINE_04, hint) <= n  # the suggested step is accepted


@pytest.mark.parametrize("step", ["1e-6", "1e-300", "5e-324"])
def test_a_tiny_step_is_refused_with_the_figure_before_sampling(tmp_path, step):
    err = _rejected(
        _write(tmp_path, GOOD.replace("step = 0.002", f"step = {step}")), "seam.step", "ceiling"
    )
    if step == "1e-6":
        assert "400,001 samples" in str(err)


def test_discretize_refuses_too_many_samples_before_allocating():
    with pytest.raises(InputError, match="MAX_SAMPLES_PER_SEAM"):
        discretize(LINE_04, np.eye(3), 1e-9)


def _polyline(n: int) -> str:
    ys = np.linspace(-0.2, 0.2, n)
    pts = ", ".join(f"[0.6, {float(y)!r}, 0.1]" for y in ys)
    return GOOD.replace("points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]", f"points = [{pts}]")


def test_waypoints_at_the_ceiling_are_accepted_above_refused(tmp_path):
    n = ceilings.MAX_WAYPOINTS_PER_SEAM
    task = load_task(_write(tmp_path, _polyline(n)))
    assert task.seam.waypoints.shape == (n, 3)
    _rejected(
        _write(tmp_path, _polyline(n + 1), "above.toml"),
        "seam.points",
        f"{n + 1:,} waypoints",
        "MAX_WAYPOINTS_PER_SEAM",
    )


def test_segment_count_is_bounded_too(tmp_path):
    n = ceilings.MAX_WAYPOINTS_PER_SEAM
    ys = np.linspace(-0.2, 0.2, n + 1)
    text = "\n".join(
        f"[[seam.segment]]\ntype = 'line'\nto = [0.6, {float(y)!r}, 0.1]" for y in ys[1:]
    )
    head = GOOD.replace("points = [[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]", "start = [0.6, -0.2, 0.1]")
    _rejected(_write(tmp_path, head + text + "\n"), "seam.segment", "MAX_WAYPOINTS_PER_SEAM")


@pytest.mark.parametrize(
    "text, field",
    [
        (GOOD.replace("[0.6, -0.2, 0.1]", "[1e200, -1e200, 0.1]"), "seam.points"),
        (GOOD.replace("[0.6, -0.2, 0.1]", "[-1e200, 0.0, 0.1]"), "seam.points"),
        (GOOD.replace("[0.6, 0.2, 0.1]", "[1000.5, 0.2, 0.1]"), "seam.points"),
        (GOOD + "[workpiece]\npoint = [0.6, 1e200, 0.1]\n", "workpiece.point"),
        (GOOD + "[workpiece]\nsize = [1e200, 1]\n", "workpiece.size"),
        (GOOD + "[tool]\ntranslation = [0, 0, 1e200]\n", "tool.translation"),
        (GOOD + "[timing]\nstandoff = 1e200\n", "timing.standoff"),
        (
            GOOD + "[workpiece.motion]\ntype = 'sine'\namplitude = 1e200\nfrequency = 1\n",
            "workpiece.motion.amplitude",
        ),
    ],
)
def test_coordinates_beyond_the_ceiling_are_refused_with_a_hint(tmp_path, text, field):
    _rejected(_write(tmp_path, text), field, "MAX_COORDINATE", "metres")


def test_a_coordinate_at_the_ceiling_is_read():
    from weldopt._schema import as_array

    arr = as_array([1e3, -1e3], (2,), InputError, max_abs=ceilings.MAX_COORDINATE)
    np.testing.assert_array_equal(arr, [1e3, -1e3])


@pytest.mark.parametrize(
    "extra, field, fix",
    [
        ("[timing]\ndt = 1e-7\n", "timing.dt", "use dt >="),
        ("[timing]\ndwell_start = 1e9\n", "timing.dwell_start", "shorten the start dwell"),
        ("[timing]\ndwell_end = 1e9\n", "timing.dwell_end", "shorten the end dwell"),
        ("[timing]\napproach_speed = 1e-9\n", "timing.approach_speed", "raise the approach speed"),
    ],
)
def test_a_trajectory_over_the_sample_ceiling_is_refused_blaming_the_cause(
    tmp_path, extra, field, fix
):
    _rejected(_write(tmp_path, GOOD + extra), field, "MAX_TRAJECTORY_SAMPLES", fix)


def test_a_crawling_travel_speed_is_refused_naming_the_speed(tmp_path):
    text = GOOD.replace("speed = 0.01", "speed = 1e-9")
    _rejected(
        _write(tmp_path, text), "seam.speed", "raise the travel speed", "100,000,000,500 samples"
    )


def test_trajectory_samples_just_below_the_ceiling_are_accepted_just_above_refused(tmp_path):
    n = ceilings.MAX_TRAJECTORY_SAMPLES
    # the lower bound of the duration: 40 s of weld + 2 x 1 s of approach and retract lines
    duration = 0.4 / 0.01 + 2 * 0.05 / 0.05
    ok = GOOD + f"[timing]\ndt = {duration / n * (1 + 1e-9)!r}\n"
    assert load_task(_write(tmp_path, ok)).min_duration == pytest.approx(duration)
    bad = GOOD + f"[timing]\ndt = {duration / n * (1 - 1e-6)!r}\n"
    _rejected(_write(tmp_path, bad, "bad.toml"), "timing.dt", f"{n:,}")


def test_simulation_step_in_the_task_is_bounded(tmp_path):
    duration = 42.0
    n = ceilings.MAX_SIMULATION_STEPS
    ok = GOOD + f"[simulation]\ndt = {duration / (n - 2)!r}\n"
    load_task(_write(tmp_path, ok))
    bad = GOOD + f"[simulation]\ndt = {duration / (n + 1)!r}\n"
    _rejected(_write(tmp_path, bad, "bad.toml"), "simulation.dt", "MAX_SIMULATION_STEPS")


def test_max_iter_is_bounded(tmp_path):
    n = ceilings.MAX_SOLVER_ITERATIONS
    assert (
        load_task(_write(tmp_path, GOOD + f"[optimize]\nmax_iter = {n}\n")).optimize.max_iter == n
    )
    _rejected(
        _write(tmp_path, GOOD + "[optimize]\nmax_iter = 100000000000000000000\n", "big.toml"),
        "optimize.max_iter",
        "MAX_SOLVER_ITERATIONS",
    )


def test_a_file_that_is_not_utf8_names_the_byte_and_line(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(GOOD.encode() + 'name = "Schwei\xdfnaht"\n'.encode("latin-1"))
    _rejected(path, None, "not UTF-8", "0xdf", "line 7")


def test_toml_nested_100000_deep_is_a_task_error(tmp_path):
    path = _write(tmp_path, "a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    _rejected(path, None, "nested too deeply")


def test_a_file_over_the_size_ceiling_is_refused_unread(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(GOOD + "#" * ceilings.MAX_FILE_BYTES + "\n")
    _rejected(path, None, "MAX_FILE_BYTES", f"{ceilings.MAX_FILE_BYTES:,}")
    at = tmp_path / "at.toml"
    at.write_text(GOOD + "#" * (ceilings.MAX_FILE_BYTES - len(GOOD) - 1) + "\n")
    assert at.stat().st_size == ceilings.MAX_FILE_BYTES
    load_task(at)


def test_a_folder_a_fifo_and_a_device_are_refused_without_blocking(tmp_path):
    import os

    _rejected(tmp_path, None, "is a folder")
    fifo = tmp_path / "task.toml"
    os.mkfifo(fifo)  # opening it for reading would block until a writer comes
    _rejected(fifo, None, "FIFO")
    _rejected(Path("/dev/zero"), None, "character device")


def test_a_path_under_a_file_is_not_found(tmp_path):
    f = _write(tmp_path, GOOD)
    _rejected(f / "task.toml", None, "file not found")


def test_a_robot_path_to_dev_zero_is_refused_naming_the_task_field(tmp_path):
    err = _rejected(_write(tmp_path, GOOD.replace('"simsys6"', '"/dev/zero"')), "robot")
    assert "/dev/zero" in str(err) and "character device" in str(err)


# ------------------------------------------------------------------ [timing] home_deg
def _home_task(tmp_path: Path, home: str, robot: str = "simsys6") -> Path:
    text = GOOD.replace('robot = "simsys6"', f'robot = "{robot}"') + f"[timing]\n{home}\n"
    return _write(tmp_path, text)


def test_home_deg_is_read_in_degrees_and_equals_home_in_radians(tmp_path):
    deg = load_task(_home_task(tmp_path, "home_deg = [0, -60, 30, 0, -60, 90]"))
    rad = load_task(_home_task(tmp_path, f"home = {np.radians([0, -60, 30, 0, -60, 90]).tolist()}"))
    assert np.array_equal(deg.timing.home, rad.timing.home)
    assert deg.timing.home[5] == pytest.approx(np.pi / 2)


@pytest.mark.parametrize(
    ("robot", "home", "field", "match"),
    [
        (
            "kuka_kr10r1420",
            "home = [0, -90, 90, 0, 90, 0]",
            "timing.home",
            r"joint A2: -90 rad is outside.*look like degrees: write home_deg = \[0, -90, 90, 0, 90, 0\]",
        ),
        (
            "simsys6",
            "home = [0, 0, 0, 0, 5, 0]",  # 5 deg meant: within the limits as degrees
            "timing.home",
            r"joint q5: 5 rad is outside.*look like degrees: write home_deg",
        ),
        (
            "simsys6",
            "home_deg = [0, -60, 30, 0, -160, 0]",
            "timing.home_deg",
            r"joint q5: -160 deg is outside the robot's position limits \[-125, 125\] deg",
        ),
        (
            "simsys6",
            "home = [0, 0, 0, 0, 0, 0]\nhome_deg = [0, 0, 0, 0, 0, 0]",
            "timing.home_deg",
            r"give home \[rad\] or home_deg \[deg\], not both",
        ),
    ],
    ids=["kuka-degrees", "small-degrees", "home-deg-outside", "both"],
)
def test_home_errors_name_the_joint_and_suggest_home_deg(tmp_path, robot, home, field, match):
    with pytest.raises(TaskFileError, match=match) as info:
        load_task(_home_task(tmp_path, home, robot))
    assert info.value.field == field


def test_a_radian_home_just_past_a_limit_gets_no_degrees_hint(tmp_path):
    with pytest.raises(TaskFileError, match=r"joint q5: 2.5 rad is outside") as info:
        load_task(_home_task(tmp_path, "home = [0, -1.2, 0.5, 0, 2.5, 0]"))
    assert "degrees" not in str(info.value)
