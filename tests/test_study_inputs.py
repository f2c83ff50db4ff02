"""weldopt study cannot mix or run away (issue 23): every input in the resume key, the grid and
workers ceilings, a bounded connection to --scheduler, Ctrl-C while workers start, keep-best
with relative mesh paths, messages naming only flags that exist.

The studies here have 2-4 points on one worker (in-process clusters where a test needs one).
"""

from __future__ import annotations

import contextlib
import csv
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from weldopt.cli import main
from weldopt.errors import InputError, OutputError, StudyFileError, WeldoptError
from weldopt.resources import robot_path
from weldopt.runs.plan import plan_task
from weldopt.study import load_study, run_study
from weldopt.study.inputs import InputsChanged, study_inputs
from weldopt.taskfile import load_task

TASK = """robot = "myrobot.toml"
[seam]
points = [[0.6, -0.2, 0.1], [0.6, {y_end}, 0.1]]
orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
speed = {speed}
step = 0.004
"""

STUDY = """task = "job.toml"
[[sweep]]
key = "seam.points[1][1]"
values = [0.1, 0.2]
[[sweep]]
key = "seam.speed"
values = [0.05, 0.1]
"""


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _setup(tmp_path: Path) -> Path:
    (tmp_path / "myrobot.toml").write_text(robot_path("simsys6").read_text())
    (tmp_path / "job.toml").write_text(TASK.format(y_end=0.2, speed=0.1))
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    return study


def _slow_robot(tmp_path: Path) -> None:
    """Edit the robot as the issue did: slower joints, a narrower q5."""
    f = tmp_path / "myrobot.toml"
    text = f.read_text().replace("velocity = 3.0", "velocity = 1.5")
    f.write_text(text.replace('["-125/180*pi", "125/180*pi"]', '["-100/180*pi", "100/180*pi"]'))


def _cluster():  # in-process: no worker start-up
    import logging

    from distributed import LocalCluster

    return LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.CRITICAL,
    )


def _reference(tmp_path: Path, y_end: float, speed: float) -> tuple[str, float]:
    f = tmp_path / f"ref_{y_end}_{speed}.toml"
    f.write_text(TASK.format(y_end=y_end, speed=speed))
    try:
        out = plan_task(load_task(f))
    except WeldoptError as exc:
        return type(exc).__name__, float("nan")
    return "ok", out.report["timing"]["duration_s"]


def test_an_edited_robot_file_never_mixes_its_rows_with_the_old_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The issue's run: half a study, the robot's velocity and q5 limits edited, a rerun. The
    rerun is refused naming the robot file (the old rows stay as they were, alone); after the
    folder's state is deleted, as the message says, every row is the edited robot's."""
    study_file = _setup(tmp_path)
    out = tmp_path / "out"

    def stop_after_first_chunk(done: int, total: int) -> None:
        if done >= 1:
            raise KeyboardInterrupt

    with _cluster() as cluster:
        address = cluster.scheduler_address
        with pytest.raises(KeyboardInterrupt):
            run_study(
                load_study(study_file),
                out,
                scheduler=address,
                chunk_size=1,
                plot=False,
                on_progress=stop_after_first_chunk,
            )
        old = _rows(out / "study.csv")
        assert 1 <= len(old) < 4
        time.sleep(0.5)  # let a cancelled chunk that was already running end
        _slow_robot(tmp_path)
        robot = str((tmp_path / "myrobot.toml").resolve())
        with pytest.raises(OutputError) as info:
            run_study(load_study(study_file), out, scheduler=address, plot=False)
        msg = str(info.value)
        assert f"the robot file {robot} (edited)" in msg and "--force" not in msg
        assert "job.toml" not in msg and "study.toml" not in msg  # only what changed
        assert _rows(out / "study.csv") == old  # nothing planned with the new robot beside
        capsys.readouterr()
        assert main(["study", str(study_file), "--out", str(out), "--scheduler", address]) == 1
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and "robot file" in err  # the CLI says it in one line
        # as the message advises: delete the state and the table, and plan again
        import shutil

        shutil.rmtree(out / ".weldopt-study")
        (out / "study.csv").unlink()
        result = run_study(load_study(study_file), out, scheduler=address, plot=False)
    assert result.planned == 4
    rows = _rows(out / "study.csv")
    for r in rows:  # every row is the edited robot's
        y, v = float(r["seam.points[1][1]"]), float(r["seam.speed"])
        status, cycle = _reference(tmp_path, y, v)
        assert (r["status"] == "ok") == (status == "ok"), r
        if status == "ok":
            assert float(r["cycle_time_s"]) == pytest.approx(cycle, abs=1e-9)
    # and the edit shows: the old robot's rows differ from the new robot's at the same points
    key = ("seam.points[1][1]", "seam.speed")
    new = {tuple(r[k] for k in key): r for r in rows}
    assert all(
        (o["cycle_time_s"], o["min_limit_margin"])
        != (
            new[tuple(o[k] for k in key)]["cycle_time_s"],
            new[tuple(o[k] for k in key)]["min_limit_margin"],
        )
        for o in old
    )


def test_a_robot_edited_while_the_study_runs_stops_it_before_a_row_of_the_new_robot(
    tmp_path: Path,
) -> None:
    """The workers check the inputs' bytes before and after each chunk: the chunk after the
    edit is refused, and the rows kept are all the old robot's."""
    study_file = _setup(tmp_path)
    out = tmp_path / "out"
    study = load_study(study_file)
    edited: list[int] = []

    def edit_after_first_chunk(done: int, total: int) -> None:
        if done >= 1 and not edited:
            _slow_robot(tmp_path)
            edited.append(done)

    with _cluster() as cluster, pytest.raises(InputsChanged, match="myrobot.toml changed"):
        run_study(
            study,
            out,
            scheduler=cluster.scheduler_address,
            chunk_size=1,
            plot=False,
            on_progress=edit_after_first_chunk,
        )
    rows = _rows(out / "study.csv")
    assert edited and len(rows) < 4
    (tmp_path / "myrobot.toml").write_text(robot_path("simsys6").read_text())  # the old robot
    for r in rows:
        y, v = float(r["seam.points[1][1]"]), float(r["seam.speed"])
        status, cycle = _reference(tmp_path, y, v)
        assert (r["status"] == "ok") == (status == "ok"), r
        if status == "ok":
            assert float(r["cycle_time_s"]) == pytest.approx(cycle, abs=1e-9)


def test_every_file_a_point_reads_is_an_input(tmp_path: Path) -> None:
    """A URDF robot (its companion and meshes, relative and package://) and mesh bodies."""
    (tmp_path / "pkg" / "urdf").mkdir(parents=True)
    (tmp_path / "pkg" / "meshes").mkdir()
    for mesh in ("l1.stl", "l2.dae"):
        (tmp_path / "pkg" / "meshes" / mesh).write_text("a mesh")
    urdf = tmp_path / "pkg" / "urdf" / "arm.urdf"
    urdf.write_text(
        '<robot name="a"><link name="l1"><collision><geometry>'
        '<mesh filename="../meshes/l1.stl"/></geometry></collision>'
        '<visual><geometry><mesh filename="package://pkg/meshes/l2.dae"/></geometry></visual>'
        "</link></robot>"
    )
    data = {
        "robot": "pkg/urdf/arm.urdf",
        "workpiece": {"type": "mesh", "file": "part.stl"},
        "obstacle": [
            {"name": "wall", "type": "box"},
            {"name": "clamp", "type": "mesh", "file": "/abs/clamp.stl"},
        ],
    }
    found = study_inputs(data, tmp_path / "job.toml")
    assert found == {
        "robot file": urdf.resolve(),
        "robot companion file": urdf.with_name("arm.urdf.toml").resolve(),
        "robot mesh 1": (tmp_path / "pkg" / "meshes" / "l1.stl").resolve(),
        "robot mesh 2": (tmp_path / "pkg" / "meshes" / "l2.dae").resolve(),
        "mesh of 'workpiece'": (tmp_path / "part.stl").resolve(),
        "mesh of 'clamp'": Path("/abs/clamp.stl"),
    }
    # and the study's digest moves with each of them
    _setup(tmp_path)
    (tmp_path / "block.stl").write_text("solid a\nendsolid a\n")
    job = tmp_path / "job.toml"
    job.write_text(
        job.read_text()
        + '[[obstacle]]\nname = "block"\ntype = "mesh"\nfile = "block.stl"\ncenter = [0, 0, 0]\n'
    )
    a = load_study(tmp_path / "study.toml")
    assert str((tmp_path / "block.stl").resolve()) in a.inputs
    (tmp_path / "block.stl").write_text("solid b\nendsolid b\n")
    assert load_study(tmp_path / "study.toml").digest != a.digest


def test_a_grid_of_60_sweeps_of_a_million_values_is_refused_in_under_a_second(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    points = ", ".join(f"[0.6, {-0.2 + 0.02 * i:.2f}, 0.1]" for i in range(20))
    (tmp_path / "job.toml").write_text(
        f'robot = "simsys6"\n[seam]\npoints = [{points}]\n'
        "orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]\nspeed = 0.1\nstep = 0.004\n"
    )
    lines = ['task = "job.toml"']
    for i in range(60):
        lines += ["[[sweep]]", f'key = "seam.points[{i // 3}][{i % 3}]"', "range = [0, 1, 1000000]"]
    study = tmp_path / "study.toml"
    study.write_text("\n".join(lines) + "\n")
    assert study.stat().st_size < 4096
    t0 = time.perf_counter()
    with pytest.raises(StudyFileError, match="MAX_STUDY_POINTS") as info:
        load_study(study)
    assert time.perf_counter() - t0 < 1.0
    assert "60 sweeps" in str(info.value) and "1e+360 points" in str(info.value)
    t0 = time.perf_counter()
    assert main(["study", str(study), "--out", str(tmp_path / "out")]) == 1
    assert time.perf_counter() - t0 < 1.0
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "1e+360" in err
    assert not (tmp_path / "out").exists()


def test_workers_are_bounded_by_the_machines_cores_and_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import os

    import weldopt.study.cluster as cluster

    study_file = _setup(tmp_path)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    monkeypatch.setattr(cluster, "physical_memory", lambda: 64 * 2**30)
    assert cluster.max_workers() == 4
    assert main(["study", str(study_file), "--out", str(tmp_path / "a"), "--workers", "12"]) == 1
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert "--workers 12" in err and "4 cores" in err and "64.0 GiB" in err
    assert "--workers 4 or fewer" in err
    monkeypatch.setattr(cluster, "physical_memory", lambda: 2**30)  # 1 GiB: 2 workers
    assert cluster.max_workers() == 2
    with pytest.raises(InputError, match="--workers 2 or fewer"):
        run_study(load_study(study_file), tmp_path / "b", workers=3)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@contextlib.contextmanager
def _server(answer: bytes | None) -> Iterator[str]:
    """A listening socket on 127.0.0.1 that accepts and stays silent, or answers ``answer``."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    srv.settimeout(0.2)
    stop = threading.Event()
    conns: list[socket.socket] = []

    def serve() -> None:
        while not stop.is_set():
            try:
                c, _ = srv.accept()
            except OSError:
                continue
            conns.append(c)
            if answer is not None:
                with contextlib.suppress(OSError):
                    c.settimeout(1.0)
                    c.recv(65536)
                    c.sendall(answer)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        t.join(2.0)
        for c in conns:
            c.close()
        srv.close()


@pytest.mark.parametrize(
    ("answer", "why"),
    [
        (None, "nothing answered within 5 s"),
        (b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok", "does not speak Dask's protocol"),
    ],
    ids=["silent", "http"],
)
def test_a_silent_or_non_dask_scheduler_is_a_one_line_error_within_10_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], answer: bytes | None, why: str
) -> None:
    study_file = _setup(tmp_path)
    out = tmp_path / "out"
    with _server(answer) as address:
        t0 = time.perf_counter()
        assert main(["study", str(study_file), "--out", str(out), "--scheduler", address]) == 1
        assert time.perf_counter() - t0 < 10.0
    err = capsys.readouterr().err
    assert err.splitlines() == [err.strip()], err  # one line
    assert address in err and why in err and "Traceback" not in err and "EiB" not in err
    assert not out.exists()


def test_keep_best_with_a_relative_mesh_path_and_robot_file(tmp_path: Path) -> None:
    """The best point's task file is written under DIR/.weldopt-study/best/: its mesh and robot
    files, relative to the task, are made absolute there; a foreign file in DIR/best/K is
    refused without advising a --force that study does not have."""
    import tomllib
    import trimesh

    _setup(tmp_path)
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box((0.1, 0.1, 0.1)).export(tmp_path / "meshes" / "block.stl")
    (tmp_path / "job.toml").write_text(
        'robot = "myrobot.toml"\n'
        "[tool]\ntranslation = [0.0, 0.0, 0.2]\ncollision = { radius = 0.02, stickout = 0.015 }\n"
        "[workpiece]\npoint = [0.8, 0.0, 0.1]\nnormal = [-1.0, 0.0, 0.0]\nsize = [0.6, 0.5]\n"
        "[seam]\npoints = [[0.8, -0.1, 0.1], [0.8, 0.1, 0.1]]\n"
        "orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]\nspeed = 0.02\nstep = 0.004\n"
        '[[obstacle]]\nname = "block"\ntype = "mesh"\nfile = "meshes/block.stl"\n'
        "center = [-0.5, -0.5, 0.0]\n"
    )
    study = tmp_path / "study.toml"
    study.write_text('task = "job.toml"\n[[sweep]]\nkey = "seam.speed"\nvalues = [0.02, 0.03]\n')
    out = tmp_path / "out"
    with _cluster() as cluster:
        result = run_study(
            load_study(study), out, scheduler=cluster.scheduler_address, keep_best=1, plot=False
        )
        assert [r["status"] for r in result.rows] == ["ok", "ok"], result.rows
        best = out / "best" / "1"
        assert (best / "report.json").exists()
        data = tomllib.loads((out / ".weldopt-study" / "best" / "1.toml").read_text())
        assert data["obstacle"][0]["file"] == str((tmp_path / "meshes" / "block.stl").resolve())
        assert data["robot"] == str((tmp_path / "myrobot.toml").resolve())
        # a file with weldopt's name that weldopt did not write, in DIR/best/2
        (out / "best" / "2").mkdir()
        (out / "best" / "2" / "report.json").write_text("{}")
        with pytest.raises(OutputError) as info:
            run_study(
                load_study(study), out, scheduler=cluster.scheduler_address, keep_best=2, plot=False
            )
    assert "--force" not in str(info.value) and "another --out" in str(info.value)


def test_ctrl_c_while_the_workers_start_prints_one_line(tmp_path: Path) -> None:
    """SIGINT to the process group as soon as the first worker process is spawned (it is still
    importing): one 'interrupted' line, status 130, no traceback, no process left."""
    import os
    import signal
    import subprocess
    import sys

    study_file = _setup(tmp_path)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "weldopt", "study", str(study_file), "--out", str(out)]
        + ["--workers", "1"],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )

    def children() -> list[str]:  # of every thread of the client
        found = []
        for task in Path(f"/proc/{proc.pid}/task").glob("*"):
            with contextlib.suppress(OSError):
                found += (task / "children").read_text().split()
        return found

    try:
        deadline = time.monotonic() + 60
        while len(children()) < 2:  # multiprocessing's resource tracker, then the worker
            assert proc.poll() is None and time.monotonic() < deadline, "no worker started"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["weldopt study: interrupted"], err
    deadline = time.monotonic() + 30
    with pytest.raises(ProcessLookupError):
        while time.monotonic() < deadline:
            os.killpg(proc.pid, 0)
            time.sleep(0.1)


def test_ctrl_c_while_weldopt_is_imported_prints_one_line(tmp_path: Path) -> None:
    """SIGINT while the command's imports run (NumPy loaded, the command not started yet)."""
    import os
    import signal
    import subprocess
    import sys

    study_file = _setup(tmp_path)
    proc = subprocess.Popen(
        [sys.executable, "-m", "weldopt", "study", str(study_file), "--out", str(tmp_path / "o")],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        maps = Path(f"/proc/{proc.pid}/maps")
        while "numpy" not in maps.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, "numpy never loaded"
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0] in ("weldopt: interrupted", "weldopt study: interrupted"), err
    assert not (tmp_path / "o").exists()
