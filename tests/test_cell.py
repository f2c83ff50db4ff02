"""A job in a cell: collision proof, sequencing, air moves, and the errors of bad cell input."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from weldopt.core.trajectory import Trajectory
from weldopt.errors import WeldoptError
from weldopt.kinematics.mdh import fk_mdh_frames
from weldopt.planning.cell.sequence import best_order
from weldopt.runs.plan import plan_task, run_plan
from weldopt.taskfile import load_task

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "job_shelf.toml"


@pytest.fixture(scope="module")
def job_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("job") / "plan"
    run_plan(load_task(EXAMPLE), out)
    return out


def _segment_box_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray, half: np.ndarray) -> float:
    """Distance from segment a-b to an axis-aligned box (centre c, half sides), by dense sampling.

    Written here, not via coal: the clamped point-to-box distance on 400 points of the segment
    (a lower bound within half the spacing, added back below).
    """
    u = np.linspace(0.0, 1.0, 400)[:, None]
    p = a + u * (b - a)
    d = np.abs(p - c) - half
    out = np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    return float(out.min()) - np.linalg.norm(b - a) / 399 / 2


def test_written_job_trajectory_clears_every_box_by_the_margin(job_folder: Path) -> None:
    task = load_task(EXAMPLE)
    traj = Trajectory.read_csv(job_folder / "trajectory.csv")
    robot = task.robot
    frames = fk_mdh_frames(robot.rows, traj.q)  # (6, K, 4, 4), the MDH table itself
    T6 = frames[5] @ robot.T_6_tcp
    tip = T6[:, :3, 3]
    z = T6[:, :3, 2]
    r, stick, margin = 0.02, 0.015, 0.005
    torch_a = tip - z * 0.2  # the flange end of the straight 0.2 m torch
    torch_b = tip - z * (stick + r)
    forearm_a, forearm_b = frames[2][:, :3, 3], frames[3][:, :3, 3]
    shelf = (np.array([0.7, 0.0, 0.15]), np.array([0.1, 0.3, 0.015]))
    plate = (np.array([0.805, 0.0, 0.14]), np.array([0.005, 0.3, 0.25]))
    worst = np.inf
    for k in range(0, len(traj.t), 3):
        for c, h in (shelf, plate):
            worst = min(worst, _segment_box_distance(torch_a[k], torch_b[k], c, h) - r)
            worst = min(worst, _segment_box_distance(forearm_a[k], forearm_b[k], c, h) - 0.045)
    assert worst >= margin - 1e-4
    rep = json.loads((job_folder / "report.json").read_text())
    assert rep["collision"]["checked"] is True
    assert rep["collision"]["min_distance_m"] >= rep["collision"]["margin_m"]


def test_job_report_and_columns(job_folder: Path) -> None:
    rep = json.loads((job_folder / "report.json").read_text())
    job = rep["job"]
    assert sorted(o["seam"] for o in job["order"]) == ["lower", "upper"]
    assert any(m["method"] == "ompl" for m in job["air_moves"])  # the shelf forces a detour
    assert job["cycle_duration_s"] == pytest.approx(
        job["weld_duration_s"] + job["air_duration_s"] + job["approach_retract_duration_s"]
    )
    traj = Trajectory.read_csv(job_folder / "trajectory.csv")
    header = (job_folder / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[-1] == "seam" and header[:-1][-3:] == ["phase", "arc_on", "gas_on"]
    assert set(traj.phase) == {"air", "approach", "weld", "retract"}
    assert set(np.unique(traj.seam[traj.phase == "weld"])) == {"lower", "upper"}
    assert set(np.unique(traj.seam[traj.phase != "weld"])) == {""}


def _job_text(extra: str = "", seams: str | None = None) -> str:
    text = EXAMPLE.read_text()
    if seams is not None:
        text = text.split("[[seam]]")[0] + seams + '\n[sequence]\norder = "given"\n'
    return text + extra


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "job.toml"
    p.write_text(text)
    return p


def test_seam_blocked_by_a_tack_is_refused_naming_it(tmp_path: Path) -> None:
    tack = (
        '\n[[obstacle]]\nname = "tack"\ntype = "sphere"\ncenter = [0.795, 0.0, 0.0]\n'
        "radius = 0.01\n"
    )
    text = EXAMPLE.read_text().replace("[[seam]]", tack + "\n[[seam]]", 1)
    out = tmp_path / "out"
    with pytest.raises(WeldoptError) as err:
        run_plan(load_task(_write(tmp_path, text)), out)
    msg = str(err.value)
    assert "collision" in msg and "'lower'" in msg and "tack" in msg and "sample" in msg
    assert not out.exists() or not any(out.iterdir())


def test_obstacle_overlapping_the_robot_at_home_is_refused(tmp_path: Path) -> None:
    box = '\n[[obstacle]]\nname = "post"\ntype = "cylinder"\ncenter = [0.0, 0.0, -0.2]\nradius = 0.05\nlength = 0.1\n'
    text = EXAMPLE.read_text().replace("[[seam]]", box + "\n[[seam]]", 1)
    with pytest.raises(WeldoptError, match="home.*base.*'post'"):
        plan_task(load_task(_write(tmp_path, text)))


@pytest.mark.parametrize(
    ("mesh", "content", "needle"),
    [("missing.stl", None, "does not exist"), ("junk.stl", "not a mesh at all", "mesh")],
)
def test_bad_mesh_file_names_the_body(
    tmp_path: Path, mesh: str, content: str | None, needle: str
) -> None:
    if content is not None:
        (tmp_path / mesh).write_text(content)
    body = f'\n[[obstacle]]\nname = "clamp"\ntype = "mesh"\nfile = "{mesh}"\ncenter = [0.5, 0.3, 0.0]\n'
    text = EXAMPLE.read_text().replace("[[seam]]", body + "\n[[seam]]", 1)
    with pytest.raises(WeldoptError) as err:
        load_task(_write(tmp_path, text))
    assert "clamp" in str(err.value) and needle in str(err.value)


def test_mesh_obstacle_is_read(tmp_path: Path) -> None:
    import trimesh

    trimesh.creation.box((0.1, 0.1, 0.1)).export(tmp_path / "block.stl")
    body = '\n[[obstacle]]\nname = "block"\ntype = "mesh"\nfile = "block.stl"\ncenter = [0.3, 0.5, 0.0]\n'
    text = EXAMPLE.read_text().replace("[[seam]]", body + "\n[[seam]]", 1)
    task = load_task(_write(tmp_path, text))
    assert task.job is not None and [b.name for b in task.job.cell.bodies][-1] == "block"


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('order = "shortest"', 'order = "fastest"', "sequence.order"),
        ("margin = 0.005", "margin = -1", "cell.margin"),
        ('type = "box"', 'type = "cone"', "obstacle[0].type"),
        ('name = "upper"', 'name = "lower"', "seam[1].name"),
    ],
)
def test_bad_cell_values_name_the_field(tmp_path: Path, old: str, new: str, field: str) -> None:
    text = EXAMPLE.read_text().replace(old, new, 1)
    with pytest.raises(WeldoptError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_task(_write(tmp_path, text))


def test_unreachable_seam_is_named(tmp_path: Path) -> None:
    text = EXAMPLE.read_text().replace(
        "[[0.8, -0.15, 0.28], [0.8, 0.15, 0.28]]", "[[1.8, -0.15, 0.28], [1.8, 0.15, 0.28]]"
    )
    with pytest.raises(WeldoptError, match="seam 'upper'"):
        plan_task(load_task(_write(tmp_path, text)))


def test_robot_base_moves_the_task_into_the_base_frame(tmp_path: Path) -> None:
    """A base moved by (dx, yaw) and the task moved the same way give the same frame-0 seams."""
    base = load_task(EXAMPLE)
    text = EXAMPLE.read_text().replace(
        "translation = [0.0, 0.0, 0.0], euler_zyx_deg = [0.0, 0.0, 0.0]",
        "translation = [1.0, 2.0, 0.5], euler_zyx_deg = [90.0, 0.0, 0.0]",
    )
    moved = load_task(_write(tmp_path, text))
    assert moved.job is not None and base.job is not None
    # world point p_w maps to frame 0 as Rz(-90) (p_w - t): check one seam start by hand
    p_w = np.array([0.8, -0.15, 0.0])
    rel = p_w - np.array([1.0, 2.0, 0.5])
    expect = np.array([rel[1], -rel[0], rel[2]])
    assert np.allclose(moved.job.seams[0].seam.waypoints[0], expect)
    assert np.allclose(base.job.seams[0].seam.waypoints[0], p_w)


def test_held_karp_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    n, dirs = 5, 2
    H = rng.uniform(1, 5, (n, dirs))
    E = rng.uniform(1, 5, (n, dirs))
    B = rng.uniform(1, 5, (n, dirs, n, dirs))
    tour, cost = best_order(
        n, dirs, lambda i, d: H[i, d], lambda a, b: B[a[0], a[1], b[0], b[1]], lambda i, d: E[i, d]
    )
    best = np.inf
    for perm in itertools.permutations(range(n)):
        for ds in itertools.product(range(dirs), repeat=n):
            c = H[perm[0], ds[0]] + E[perm[-1], ds[-1]]
            c += sum(B[perm[k], ds[k], perm[k + 1], ds[k + 1]] for k in range(n - 1))
            best = min(best, c)
    assert cost == pytest.approx(best)
    assert sorted(i for i, _ in tour) == list(range(n))


def test_single_seam_task_is_not_a_job() -> None:
    from weldopt.resources import example_path

    task = load_task(example_path())
    assert task.job is None
    assert "collision" not in plan_task(task).report


def test_the_job_with_its_ompl_detours_is_reproducible_across_processes(
    job_folder: Path, tmp_path: Path
) -> None:
    import subprocess
    import sys

    rep = json.loads((job_folder / "report.json").read_text())
    assert any(m["method"] == "ompl" for m in rep["job"]["air_moves"])
    out = tmp_path / "again"
    subprocess.run(
        [sys.executable, "-m", "weldopt", "plan", str(EXAMPLE), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    # another process, another load: the same seeded detours, so the same bytes
    assert (out / "trajectory.csv").read_bytes() == (job_folder / "trajectory.csv").read_bytes()


@pytest.mark.parametrize(
    "motion",
    [
        'type = "sine"\nmean = 0.001\namplitude = -0.003\nfrequency = 0.7\nphase = 0.3',
        'type = "ramp"\nstart = 0.002\nend = -0.004\nt0 = 1.0\nt1 = 3.0',
        'type = "table"\npoints = [[0.0, -0.002], [8.0, 0.004], [12.0, 0.0015]]',
    ],
)
def test_a_driven_plate_is_checked_as_the_box_it_sweeps(tmp_path: Path, motion: str) -> None:
    text = EXAMPLE.read_text().replace(
        "size = [0.6, 0.5]\n", f"size = [0.6, 0.5]\n\n[workpiece.motion]\n{motion}\n", 1
    )
    task = load_task(_write(tmp_path, text))
    assert task.job is not None
    t = np.linspace(0.0, 60.0, 600_001)  # the offsets by dense sampling, not offset_range
    off = task.workpiece.motion.offset(t)
    plate = next(b for b in task.job.cell.bodies if b.name == "plate")
    assert plate.size is not None
    n = np.array([-1.0, 0.0, 0.0])  # the plate's normal, towards the robot
    centre = plate.T_0_body[:3, 3]
    surface = (centre - np.array([0.8, 0.0, 0.14])) @ n + plate.size[2] / 2  # along n from point
    back = surface - plate.size[2]
    assert surface == pytest.approx(off.max(), abs=1e-6)
    assert back == pytest.approx(off.min() - 0.01, abs=1e-6)  # the example's 1 cm plate


def test_a_plate_driven_into_the_torch_is_a_collision(tmp_path: Path) -> None:
    text = EXAMPLE.read_text().replace(
        "size = [0.6, 0.5]\n",
        'size = [0.6, 0.5]\n\n[workpiece.motion]\ntype = "constant"\nvalue = 0.012\n',
        1,
    )
    with pytest.raises(WeldoptError) as err:
        plan_task(load_task(_write(tmp_path, text)))
    assert "collision" in str(err.value) and "'plate'" in str(err.value)
