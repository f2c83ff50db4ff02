"""The rough edges of issue 17: CSV writer and output rate, bundled examples by name, the
``--all-branches`` ranking, the reach message and the millimetre hint (also on the ceilings a
seam typed in millimetres meets first), degree files, ``jacobian-check --q``."""

from __future__ import annotations

import csv
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from weldopt import load_task
from weldopt._io import read_csv, write_csv, write_csv_rows
from weldopt.cli import main
from weldopt.core.rotations import euler_zyx
from weldopt.errors import InputError, TaskFileError, Unreachable
from weldopt.resources import bundled_examples, example_path, find_example


# ------------------------------------------------------------------ the CSV writer
def test_vectorised_writer_writes_the_bytes_of_the_cell_by_cell_writer(tmp_path, rng):
    x = rng.standard_normal(300) * 10.0 ** rng.integers(-20, 20, 300)
    x[:6] = [0.0, -0.0, np.nan, np.inf, -np.inf, 1e16]
    cols = [
        x,
        rng.uniform(-1, 1, 300).astype(np.float32),
        np.arange(300),
        np.arange(300) % 2 == 0,
        np.array(["weld", 'a "quoted", label', "line\nbreak"] * 100),
    ]
    header = ["x", "f32", "k", "flag", "label"]
    a = write_csv(tmp_path / "new.csv", header, cols)
    b = write_csv_rows(tmp_path / "old.csv", header, cols)
    assert a.read_bytes() == b.read_bytes()
    with open(a, newline="") as fh:  # the standard csv reader agrees with the fields
        rows = list(csv.reader(fh))
    assert rows[3][4] == "line\nbreak" and rows[2][4] == 'a "quoted", label'


def test_read_csv_returns_the_written_floats_bit_for_bit(tmp_path, rng):
    x = rng.standard_normal((1000, 3)) * np.exp(rng.uniform(-30, 30, (1000, 3)))
    write_csv(tmp_path / "x.csv", ["a", "b", "c"], list(x.T))
    back = read_csv(tmp_path / "x.csv")
    for i, name in enumerate("abc"):
        assert np.array_equal(back[name].view(np.int64), x[:, i].view(np.int64))


def test_output_stride_keeps_every_mth_step_and_refuses_a_non_multiple():
    from weldopt.simulation.simulate import output_stride

    assert output_stride(0.001, None) == 1
    assert output_stride(0.001, 0.004) == 4
    assert output_stride(0.001, 0.001) == 1
    for bad in (0.0015, 0.0005, float("nan")):
        with pytest.raises(InputError, match="whole multiple"):
            output_stride(0.001, bad)


def test_simulate_refuses_a_bad_output_dt_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", "seam_contact", "--out", str(out), "--output-dt", "0.0015"]) == 1
    assert "whole multiple" in capsys.readouterr().err
    assert not out.exists() or not any(p for p in out.iterdir() if not p.name.startswith("."))


# ------------------------------------------------------------------ bundled examples by name
@pytest.mark.parametrize("name", ["seam_line", "seam_line.toml", "seam_l"])
def test_a_bundled_example_loads_by_name(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # not in the checkout: no file of that name here
    task = load_task(name)
    stem = name.removesuffix(".toml")
    assert Path(task.path).resolve() == example_path(f"{stem}.toml").resolve()


def test_a_file_of_that_name_wins_over_the_bundled_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = example_path("seam_line.toml").read_text().replace("simsys6", "simsys6")
    Path("seam_line.toml").write_text(text)
    assert find_example("seam_line.toml") is None
    assert Path(load_task("seam_line.toml").path).resolve() == (tmp_path / "seam_line.toml")


def test_an_unknown_name_lists_the_bundled_examples(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(TaskFileError) as info:
        load_task("seam_q")
    msg = str(info.value)
    assert "not the name of a bundled example" in msg
    assert all(n in msg for n in bundled_examples()) and "seam_line" in bundled_examples()


def test_the_cli_says_when_it_uses_the_bundled_copy(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "nosuch", "--out", "o"]) == 1
    err = capsys.readouterr().err
    assert "bundled" in err and "seam_arc" in err
    assert main(["plan", "seam_line", "--out", "o"]) == 0
    assert "the bundled example" in capsys.readouterr().out


# ------------------------------------------------------------------ --all-branches ranking
def _cand(branch: str, margin: float, objective: float, ok: bool = True) -> SimpleNamespace:
    return SimpleNamespace(
        branch=branch, ok=ok, objective=objective, extras={"min_limit_margin": margin}
    )


def test_the_larger_margin_wins_over_a_2_percent_lower_objective():
    from weldopt.planning.seam.plan import rank_paths

    # the case of the issue: front-down-noflip 3.0 % / 3.4363, front-up-flip 13.9 % / 3.5178
    c = [_cand("front-down-noflip", 0.030, 3.43631), _cand("front-up-flip", 0.139, 3.51778)]
    assert rank_paths(c)[0].branch == "front-up-flip"
    # beyond 15 % more margin no longer outranks the objective; an unverified path is last
    c = [_cand("a", 0.30, 2.0), _cand("b", 0.16, 1.0), _cand("c", 0.9, 0.1, ok=False)]
    assert [r.branch for r in rank_paths(c)] == ["b", "a", "c"]
    # within one bucket the objective decides
    assert rank_paths([_cand("a", 0.06, 2.0), _cand("b", 0.09, 1.0)])[0].branch == "b"


@pytest.mark.slow
def test_all_branches_on_the_bundled_seam_keeps_the_larger_margin():
    from weldopt.runs.plan import plan_task

    task = load_task("seam_torch")  # where the issue saw 3.0 % chosen over 13.9 %
    seam = plan_task(task, all_branches=True).seam
    ok = [r for r in seam.candidates if r.ok]
    assert len(ok) > 1
    best_margin = max(r.extras["min_limit_margin"] for r in ok)
    # the chosen path has the largest margin (all the bundled seam's margins are below 15 %)
    assert seam.path.extras["min_limit_margin"] == best_margin
    assert seam.path.objective > min(r.objective for r in ok)  # not the lowest objective


# ------------------------------------------------------------------ the reach message
def _far_task(tmp_path: Path, points: str) -> Path:
    text = example_path("seam_line.toml").read_text()
    lines = [f"points = {points}" if ln.startswith("points =") else ln for ln in text.splitlines()]
    p = tmp_path / "far.toml"
    p.write_text("\n".join(lines).replace('robot = "simsys6"', f'robot = "{_robot_file()}"'))
    return p


def _robot_file() -> str:
    from weldopt.resources import robot_path

    return str(robot_path("simsys6"))


def test_an_unreachable_seam_says_it_once_with_the_distance_and_a_mm_hint(tmp_path, robot):
    from weldopt.runs.plan import plan_task

    task = load_task(_far_task(tmp_path, "[[550, -0.05, 100], [550, 0.05, 100]]"))
    with pytest.raises(Unreachable) as info:
        plan_task(task)
    msg = str(info.value)
    assert msg.count("out of reach") == 1 and msg.count("beyond the outer reach") == 1
    assert "did you mean mm? weldopt takes metres" in msg
    # the distance: the wrist centre's from the shoulder minus the reach (independent geometry)
    geo_reach = 0.9  # l1 + l2 of simsys6 (docs/ik.md)
    p = np.array([550.0, -0.05, 100.0])
    shoulder = np.array([0.0, 0.0, _r1(robot)])  # the no-tool robot: TCP = flange = wrist
    assert info.value.distance == pytest.approx(np.linalg.norm(p - shoulder) - geo_reach, abs=1e-6)


def _r1(robot) -> float:
    from weldopt.kinematics.ik_geometry import arm_geometry

    return float(arm_geometry(robot.rows).r1)


def test_a_slightly_unreachable_seam_gets_no_mm_hint(tmp_path):
    from weldopt.runs.plan import plan_task

    task = load_task(_far_task(tmp_path, "[[0.6, 0.2, 0.1], [0.6, 0.9, 0.1]]"))
    with pytest.raises(Unreachable) as info:
        plan_task(task)
    msg = str(info.value)
    assert "beyond the outer reach" in msg and "mm?" not in msg
    assert msg.count("the pose is out of reach") == 0


def test_ik_cli_hints_at_millimetres(capsys):
    assert main(["ik", "--xyz", "600", "0", "100"]) == 1
    err = capsys.readouterr().err
    assert "beyond the outer reach" in err and "did you mean mm? weldopt takes metres" in err
    assert main(["ik", "--xyz", "1.5", "0", "0.5"]) == 1
    assert "mm?" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "step, field",
    [("0.002", "seam.step"), ("0.01", "seam.speed")],
    ids=["sample-ceiling", "trajectory-ceiling"],
)
def test_a_long_seam_typed_in_mm_hits_a_ceiling_that_gives_the_mm_hint(
    tmp_path, capsys, step, field
):
    # 550 mm in front, 100 mm long, typed as metres: a 100 m seam, refused by a ceiling
    # (50,001 samples at 2 mm; at 1 cm, a weld of 10,000 s) before any reach is checked
    task = _far_task(tmp_path, "[[550, -50, 100], [550, 50, 100]]")
    text = task.read_text()
    assert "step = 0.002" in text
    task.write_text(text.replace("step = 0.002", f"step = {step}"))
    out = tmp_path / "out"
    assert main(["plan", str(task), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"field '{field}'" in err and "more than the ceiling" in err
    # the seam read as millimetres, by hand: [0.55, -0.05, 0.1] m
    assert "(did you mean mm? weldopt takes metres: [0.55, -0.05, 0.1] m is within reach)" in err
    assert "Traceback" not in err
    assert not out.exists()


def test_a_job_seam_typed_in_mm_gets_the_hint_on_the_sample_ceiling(tmp_path, capsys):
    text = example_path("job_shelf.toml").read_text()
    metres = "points = [[0.8, -0.15, 0.0], [0.8, 0.15, 0.0]]"
    assert metres in text
    task = tmp_path / "job.toml"
    task.write_text(
        text.replace(metres, "points = [[800, -150, 0], [800, 150, 0]]").replace(
            'robot = "simsys6"', f'robot = "{_robot_file()}"'
        )
    )
    out = tmp_path / "out"
    assert main(["plan", str(task), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "field 'seam[0].step'" in err and "MAX_SAMPLES_PER_SEAM" in err
    assert "(did you mean mm? weldopt takes metres: [0.8, -0.15, 0] m is within reach)" in err
    assert not out.exists()


def test_a_ceiling_on_a_seam_in_metres_gets_no_mm_hint(tmp_path, capsys):
    task = _far_task(tmp_path, "[[0.6, -0.2, 0.1], [0.6, 0.2, 0.1]]")
    task.write_text(task.read_text().replace("step = 0.002", "step = 0.000001"))
    out = tmp_path / "out"
    assert main(["plan", str(task), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "MAX_SAMPLES_PER_SEAM" in err and "mm?" not in err
    assert not out.exists()


# ------------------------------------------------------------------ degrees
def test_plan_deg_writes_the_same_rows_in_degrees(tmp_path):
    out = tmp_path / "o"
    assert main(["plan", "seam_line", "--out", str(out), "--deg"]) == 0
    rad = read_csv(out / "trajectory.csv")
    deg = read_csv(out / "trajectory_deg.csv")
    assert list(rad) == list(deg)
    assert np.array_equal(rad["t"], deg["t"]) and np.array_equal(rad["phase"], deg["phase"])
    for name in [f"{p}{i}" for p in ("q", "qd", "qdd") for i in range(1, 7)]:
        np.testing.assert_allclose(deg[name], rad[name] * 180.0 / np.pi, rtol=1e-15, atol=1e-300)
    assert main(["plan", "seam_line", "--out", str(out)]) == 0  # without --deg: gone again
    assert not (out / "trajectory_deg.csv").exists()


# ------------------------------------------------------------------ jacobian-check --q
def test_jacobian_check_at_the_users_configuration_against_a_finite_difference(robot, capsys):
    from weldopt.kinematics.jacobian_check import check_jacobians

    q_deg = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    q = np.radians(q_deg)

    def x(qq: np.ndarray) -> np.ndarray:
        T = robot.fk(qq)
        return np.r_[T[:3, 3], euler_zyx(T[:3, :3])]

    h = 1e-6
    J_fd = np.column_stack([(x(q + h * e) - x(q - h * e)) / (2 * h) for e in np.eye(6)])
    check = check_jacobians(robot, q=q)
    assert np.array_equal(check.q, q[None, :])
    Ja = robot.jacobian(q, "analytic")
    np.testing.assert_allclose(Ja, J_fd, atol=1e-8)
    assert check.error[0] == pytest.approx(np.abs(Ja - J_fd).max(), abs=1e-8)

    assert main(["jacobian-check", "--q", *map(str, q_deg)]) == 0
    out = capsys.readouterr().out
    assert "q = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0] deg" in out
    assert f"{Ja[0, 1]:.6f}" in out  # the analytic Jacobian's entry dx/dq2 in the table
    assert "m/rad" in out and "rad/rad" in out


def test_jacobian_check_q_needs_six_numbers(capsys):
    with pytest.raises(SystemExit) as info:
        main(["jacobian-check", "--q", "1", "2", "3"])
    assert info.value.code == 2
