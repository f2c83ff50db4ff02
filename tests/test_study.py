"""weldopt study: a study equals its points planned one by one, on any scheduler; resume; errors.

The reference for each point is the task file written out with the value in it, read by
``load_task`` and planned by ``plan_task`` (not the study's own data path); the external
scheduler and the resumed run are compared with the embedded one's ``study.csv``.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest
import tomllib

from weldopt.cli import main
from weldopt.errors import InputError, OutputError, StudyFileError, WeldoptError
from weldopt.runs.plan import plan_task
from weldopt.study import load_study, run_study
from weldopt.study.point import status_word
from weldopt.study.runner import split_chunks
from weldopt.study.toml_out import dumps
from weldopt.taskfile import load_task

TASK = """robot = "simsys6"
[seam]
points = [[0.6, -0.2, 0.1], [0.6, {y_end}, 0.1]]
orientation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
speed = {speed}
step = 0.004
"""
Y_END = (0.1, 0.9)  # reachable, out of reach
SPEED = (0.1, 3.0)  # holdable, too fast for the joints

STUDY = """task = "job.toml"
[[sweep]]
key = "seam.points[1][1]"
values = [0.1, 0.9]
[[sweep]]
key = "seam.speed"
values = [0.1, 3.0]
"""

TIMING = {"plan_time_s"}


def _study(tmp_path: Path, text: str = STUDY) -> Path:
    (tmp_path / "job.toml").write_text(TASK.format(y_end=0.2, speed=0.1))
    p = tmp_path / "study.toml"
    p.write_text(text)
    return p


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _reference(tmp_path: Path, y_end: float, speed: float) -> dict[str, object]:
    f = tmp_path / f"ref_{y_end}_{speed}.toml"
    f.write_text(TASK.format(y_end=y_end, speed=speed))
    try:
        out = plan_task(load_task(f))
    except WeldoptError as exc:
        return {"status": status_word(exc)}
    return {
        "status": "ok",
        "branch": out.report["branch"],
        "min_limit_margin": out.report["extras"]["min_limit_margin"],
        "cycle_time_s": out.report["timing"]["duration_s"],
    }


def _cluster(n_workers: int = 1, processes: bool = False):
    import logging

    from distributed import LocalCluster

    return LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=processes,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.CRITICAL,
    )


def test_a_study_equals_its_points_planned_one_by_one_and_an_external_scheduler_agrees(
    tmp_path: Path,
) -> None:
    study = _study(tmp_path)
    out = tmp_path / "embedded"
    assert main(["study", str(study), "--out", str(out), "--workers", "1", "--keep-best", "1"]) == 0
    rows = _rows(out / "study.csv")
    assert list(rows[0])[:3] == ["seam.points[1][1]", "seam.speed", "status"]
    assert len(rows) == 4
    statuses = set()
    for r in rows:
        y, v = float(r["seam.points[1][1]"]), float(r["seam.speed"])
        ref = _reference(tmp_path, y, v)
        assert r["status"] == ref["status"], (y, v, r["reason"])
        statuses.add(r["status"])
        if ref["status"] == "ok":
            assert r["branch"] == ref["branch"]
            assert float(r["min_limit_margin"]) == pytest.approx(ref["min_limit_margin"], abs=1e-9)
            assert float(r["cycle_time_s"]) == pytest.approx(ref["cycle_time_s"], abs=1e-9)
            assert r["seam"] == r["sample"] == ""
        else:
            assert r["reason"] and r["seam"] == "seam"
    assert "ok" in statuses and len(statuses) >= 2  # both a feasible and a failing point
    assert (out / "study.png").stat().st_size > 0
    best = out / "best" / "1"
    assert (best / "report.json").exists() and (best / ".weldopt-manifest.json").exists()

    with _cluster() as cluster:
        ext = tmp_path / "external"
        run_study(load_study(study), ext, scheduler=cluster.scheduler_address, plot=False)
    other = _rows(ext / "study.csv")
    assert [{k: v for k, v in r.items() if k not in TIMING} for r in other] == [
        {k: v for k, v in r.items() if k not in TIMING} for r in rows
    ]


def test_a_rerun_after_an_interrupted_run_plans_only_the_missing_points(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import weldopt.runs.plan

    calls: list[float] = []
    real = weldopt.runs.plan.plan_result  # what a study point plans with

    def counted(task, **kw):
        calls.append(task.speed)
        return real(task, **kw)

    monkeypatch.setattr(weldopt.runs.plan, "plan_result", counted)
    study = load_study(_study(tmp_path))
    out = tmp_path / "out"

    def stop_after_first_chunk(done: int, total: int) -> None:
        if done >= 1:
            raise KeyboardInterrupt

    with _cluster() as cluster:
        with pytest.raises(KeyboardInterrupt):
            run_study(
                study,
                out,
                scheduler=cluster.scheduler_address,
                chunk_size=1,
                plot=False,
                on_progress=stop_after_first_chunk,
            )
        finished = len(_rows(out / "study.csv"))
        assert 1 <= finished < 4
        time.sleep(0.5)  # let cancelled chunks that were already running end
        calls.clear()
        result = run_study(study, out, scheduler=cluster.scheduler_address, plot=False)
    assert len(calls) == 4 - finished == result.planned
    assert len(_rows(out / "study.csv")) == 4


def test_chunks_are_guided_large_first_and_small_at_the_end_and_cover_the_points() -> None:
    """1,000 points on 2 workers: a quarter of each worker's remaining share, at most 25."""
    pending = list(range(1000))
    chunks = split_chunks(pending, 2)
    assert [p for c in chunks for p in c] == pending  # every point once, in grid order
    sizes = [len(c) for c in chunks]
    # by hand: 25 while ceil(r / 8) >= 25, i.e. while r > 192 points remain (33 chunks: 825
    # points, 175 left); then ceil(175 / 8) = 22, ceil(153 / 8) = 20, ...; 2-point chunks at
    # r = 15, 13, 11, 9, and the last 7 points one by one
    assert sizes[:33] == [25] * 33 and sizes[33:35] == [22, 20]
    assert sizes == sorted(sizes, reverse=True) and sizes[-11:] == [2] * 4 + [1] * 7
    assert [len(c) for c in split_chunks(pending[:10], 4)] == [1] * 10  # ceil(r / 16) = 1
    assert [len(c) for c in split_chunks(pending[:7], 1, chunk_size=3)] == [3, 3, 1]


def test_a_bad_sweep_key_is_an_error_naming_it_before_any_work(tmp_path: Path, capsys) -> None:
    for key, why in (
        ("seam.nope", "no key 'nope'"),
        ("seam.points[5][0]", "out of range"),
        ("robot", "not a number"),
        ("seam.points[0]", "not a number"),
        ("seam..speed", "dotted names"),
    ):
        p = _study(tmp_path, STUDY.replace("seam.speed", key))
        with pytest.raises(StudyFileError, match="sweep") as info:
            load_study(p)
        assert key in str(info.value) and why in str(info.value)
        out = tmp_path / "never"
        assert main(["study", str(p), "--out", str(out)]) == 1
        err = capsys.readouterr().err
        assert key in err and "Traceback" not in err
        assert not out.exists()


def test_study_file_values_and_ceiling_are_checked(tmp_path: Path) -> None:
    cases = {
        "range = [0, 1, 0]": "count must be a positive integer",
        "range = [0, 1]": "lo, hi, count",
        "values = []": "non-empty",
        "values = [1, nan]": "finite",
        "range = [0.0, 1.0, 2000000]": "MAX_STUDY_POINTS",
    }
    for text, why in cases.items():
        p = _study(tmp_path, STUDY.replace("values = [0.1, 3.0]", text))
        with pytest.raises(StudyFileError, match=why):
            load_study(p)
    grid = STUDY.replace("values = [0.1, 0.9]", "range = [0, 1, 1000]").replace(
        "values = [0.1, 3.0]", "range = [0, 1, 1001]"
    )
    with pytest.raises(StudyFileError, match="MAX_STUDY_POINTS"):
        load_study(_study(tmp_path, grid))
    with pytest.raises(StudyFileError, match="rank"):
        load_study(_study(tmp_path, STUDY + '[objective]\nrank = ["speed"]\n'))


def test_a_value_the_task_reader_refuses_is_that_points_status(tmp_path: Path) -> None:
    from weldopt.study.point import evaluate_point

    study = load_study(_study(tmp_path))
    row = evaluate_point(study.point_data([0.1, -1.0]), study.task_path)
    assert row["status"] == "task_file_error" and "seam.speed" in row["reason"]


def test_unreachable_scheduler_is_a_clear_error_within_10_s(tmp_path: Path, capsys) -> None:
    study_file = _study(tmp_path)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        run_study(load_study(study_file), tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert time.perf_counter() - t0 < 10.0
    assert not (tmp_path / "out").exists()  # nothing left behind
    t0 = time.perf_counter()
    out = tmp_path / "cli"
    assert (
        main(["study", str(study_file), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]) == 1
    )
    assert time.perf_counter() - t0 < 10.0
    err = capsys.readouterr().err
    assert "tcp://127.0.0.1:9" in err and "dask scheduler" in err and "Traceback" not in err
    assert not out.exists()


def test_another_study_or_foreign_files_in_the_folder_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "study.csv").write_text("mine\n")
    study = load_study(_study(tmp_path))
    with pytest.raises(OutputError, match="did not write"):
        run_study(study, out, scheduler="tcp://127.0.0.1:9")
    assert (out / "study.csv").read_text() == "mine\n"
    out2 = tmp_path / "out2"
    (out2 / ".weldopt-study").mkdir(parents=True)
    (out2 / ".weldopt-study" / "state.json").write_text('{"digest": "other"}')
    with pytest.raises(OutputError, match="another study"):
        run_study(study, out2, scheduler="tcp://127.0.0.1:9")


def test_best_point_task_files_read_back_as_the_same_data() -> None:
    data = {
        "robot": "simsys6",
        "name": 'a "quoted" name',
        "seam": {"points": [[0.6, -0.2, 0.1], [0.6, 0.2, 1e-05]], "speed": 0.01, "n": 3},
        "timing": {"home": [0.0, -1.5, 1.5, 0.0, 0.5, 0.0], "on": True},
        "seg": [{"type": "line", "to": [1.0, 2.0, 3.0]}, {"type": "arc", "sub": {"x": 1}}],
    }
    assert tomllib.loads(dumps(data)) == data


class _DieOnce:
    """A Dask worker plugin (test only): the first worker to plan the point with this speed
    writes its pid into ``marker`` and exits at once, as a killed worker process would (every
    worker that plans it, with ``always``)."""

    def __init__(self, marker: str, speed: float, always: bool = False) -> None:
        self.marker, self.speed, self.always = marker, speed, always

    def setup(self, worker) -> None:  # noqa: ANN001 - distributed's hook
        import os

        import weldopt.study.point as point

        real, marker, speed, always = point.evaluate_point, self.marker, self.speed, self.always

        def evaluate_point(data, task_path):  # noqa: ANN001, ANN202
            if data["seam"]["speed"] == speed and (always or not os.path.exists(marker)):
                with open(marker, "w") as fh:
                    fh.write(str(os.getpid()))
                os._exit(1)
            return real(data, task_path)

        point.evaluate_point = evaluate_point


def test_a_worker_that_dies_mid_chunk_has_its_chunk_retried_and_the_study_completes(
    tmp_path: Path,
) -> None:
    import os
    import sys

    import cloudpickle
    from distributed import Client
    from distributed.diagnostics.plugin import WorkerPlugin

    study_file = _study(tmp_path)
    marker = tmp_path / "died.pid"
    plugin = type("DieOnce", (_DieOnce, WorkerPlugin), {})(str(marker), 3.0)
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        with _cluster(n_workers=2, processes=True) as cluster, Client(cluster) as client:
            client.register_plugin(plugin)
            pids = set(client.run(os.getpid).values())
            result = run_study(
                load_study(study_file),
                tmp_path / "out",
                scheduler=cluster.scheduler_address,
                chunk_size=2,
                plot=False,
            )
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    dead = int(marker.read_text())
    assert dead in pids  # a worker of the cluster died while planning its chunk
    with pytest.raises(ProcessLookupError):
        os.kill(dead, 0)
    rows = _rows(tmp_path / "out" / "study.csv")
    assert result.planned == len(rows) == 4
    for r in rows:  # the chunk of the dead worker was planned again, in full
        ref = _reference(tmp_path, float(r["seam.points[1][1]"]), float(r["seam.speed"]))
        assert r["status"] == ref["status"], r
        if ref["status"] == "ok":
            assert float(r["cycle_time_s"]) == pytest.approx(ref["cycle_time_s"], abs=1e-9)


def test_a_chunk_that_kills_every_worker_is_a_clear_error_and_the_finished_points_are_kept(
    tmp_path: Path,
) -> None:
    import sys

    import cloudpickle
    import dask
    from distributed import Client
    from distributed.diagnostics.plugin import WorkerPlugin

    from weldopt.study.runner import _StudyFolder

    study = load_study(_study(tmp_path))
    plugin = type("DieAlways", (_DieOnce, WorkerPlugin), {})(str(tmp_path / "pid"), 3.0, True)
    out = tmp_path / "out"
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        with (
            dask.config.set({"distributed.scheduler.allowed-failures": 0}),
            _cluster(n_workers=1, processes=True) as cluster,
            Client(cluster) as client,
        ):
            client.register_plugin(plugin)
            with pytest.raises(
                WeldoptError, match=r"chunk of 1 points (\d) \.\.\. \1 .*killed every worker"
            ):
                run_study(study, out, scheduler=cluster.scheduler_address, chunk_size=1, plot=False)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    missing = study.n_points - len(_StudyFolder(out, study).done())
    with _cluster() as cluster:  # the rerun plans the rest
        result = run_study(study, out, scheduler=cluster.scheduler_address, plot=False)
    assert result.planned == missing >= 1 and len(_rows(out / "study.csv")) == 4


def test_the_progress_bar_shows_points_done_the_rate_of_this_run_and_the_time_left() -> None:
    from rich.console import Console

    from weldopt.cli.study_cmd import progress_bar

    clock = [100.0]
    console = Console(width=120, record=True, force_terminal=False)
    bar = progress_bar(console, get_time=lambda: clock[0])
    task = bar.add_task("study", total=100, completed=40, first=40)  # 40 found in the folder

    def line() -> str:
        return " ".join(str(c.render(bar.tasks[task])).strip() for c in bar.columns[2:])

    assert line() == "40/100 - points/s -:--:-- left"
    clock[0] += 4.0
    bar.update(task, completed=50)  # 10 planned in 4 s: 2.5 points/s, 50 left: 20 s
    assert line() == "50/100 2.5 points/s 0:00:20 left"
    clock[0] += 36.0
    bar.update(task, completed=80)  # 40 in 40 s: 1 point/s, 20 left: 20 s
    assert line() == "80/100 1.0 points/s 0:00:20 left"
    clock[0] += 4000.0
    bar.update(task, completed=81)  # 41 in 4040 s, 19 left: 1872.2 s -> 1873 s
    assert line() == "81/100 0.0 points/s 0:31:13 left"
    bar.update(task, completed=100)
    assert line().endswith("0:00:00 left")


def test_study_points_of_a_cell_job_equal_the_full_plan_of_each_point(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The bundled placement study's path (worker NLP cache, in memory) against plan_task of
    the cell task file written out with the base moved (its own NLPs, no cache)."""
    import weldopt.planning.seam.nlp as seam_nlp
    import weldopt.study.point as point
    from weldopt.resources import example_path

    built: list[int] = []
    real_build = seam_nlp.build_seam_nlp

    def counted(robot, n, *a, **kw):  # noqa: ANN001, ANN202
        built.append(n)
        return real_build(robot, n, *a, **kw)

    monkeypatch.setattr(point, "_NLP_CACHE", {})
    monkeypatch.setattr(seam_nlp, "build_seam_nlp", counted)
    study = load_study(example_path().parent / "studies" / "placement.toml")
    text = study.task_path.read_text()
    assert text.count("translation = [0.0, 0.0, 0.0]") == 1
    statuses = []
    for x, y in ((0.45, -0.6), (0.15, 0.3), (0.6, 0.0), (-0.6, 0.0)):
        row = point.evaluate_point(study.point_data([x, y]), study.task_path)
        f = tmp_path / f"cell_{x}_{y}.toml"
        f.write_text(
            text.replace("translation = [0.0, 0.0, 0.0]", f"translation = [{x}, {y}, 0.0]")
        )
        try:
            out = plan_task(load_task(f))
        except WeldoptError as exc:
            assert row["status"] == status_word(exc), (x, y, row["reason"])
            statuses.append(row["status"])
            continue
        assert row["status"] == "ok", (x, y, row["reason"])
        statuses.append("ok")
        assert row["branch"] == out.report["branch"]
        assert row["min_limit_margin"] == pytest.approx(
            out.report["extras"]["min_limit_margin"], abs=1e-9
        )
        assert row["min_distance_m"] == pytest.approx(
            out.report["collision"]["min_distance_m"], abs=1e-9
        )
        assert row["cycle_time_s"] == pytest.approx(out.report["timing"]["duration_s"], abs=1e-9)
    assert statuses == ["ok", "ok", "collision_found", "unreachable"]
    # the study's two feasible points shared one NLP, built once (by the cache: the references
    # build theirs in plan_seam, which this count does not see)
    assert len(built) == 1


def test_a_worker_reads_a_robot_file_once_and_again_when_it_changes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """cached_robot: the same object while the file's bytes are the same, a new robot with the
    new values once the file is edited; a bundled name is kept by name; a missing file is the
    loader's error, not a cached one."""
    import weldopt.study.point as point
    from weldopt.errors import RobotFileError
    from weldopt.resources import robot_path

    monkeypatch.setattr(point, "_ROBOT_CACHE", {})
    f = tmp_path / "arm.toml"
    text = robot_path("simsys6").read_text()
    f.write_text(text)
    a = point.cached_robot(f)
    assert point.cached_robot(f) is a
    assert a.limits.velocity[0] == 3.0
    f.write_text(text.replace("velocity = 3.0", "velocity = 2.5", 1))
    b = point.cached_robot(f)
    assert b is not a and b.limits.velocity[0] == 2.5
    assert point.cached_robot("simsys6") is point.cached_robot("simsys6")
    with pytest.raises(RobotFileError, match="nope.toml"):
        point.cached_robot(tmp_path / "nope.toml")
    # a URDF is read every time (its meshes give the collision shapes)
    urdf = b.write_urdf(tmp_path / "arm.urdf")
    assert point.cached_robot(urdf) is not point.cached_robot(urdf)
    assert len(point._ROBOT_CACHE) == 3  # the file before and after the edit, simsys6
    # a study point planned with the cached robot is the point planned from the file
    task = tmp_path / "job.toml"
    task.write_text(TASK.format(y_end=0.2, speed=0.1).replace('"simsys6"', '"arm.toml"'))
    data = tomllib.loads(task.read_text())
    row = point.evaluate_point(data, task)
    ref = plan_task(load_task(task))
    assert row["status"] == "ok" and row["cycle_time_s"] == ref.report["timing"]["duration_s"]
    assert point.cached_robot(f) is b  # the point used (and kept) the edited file's robot


def _worker_settings() -> dict[str, object]:
    import os

    import dask

    from weldopt.study.runner import QUIET_CLUSTER

    return {
        "MALLOC_TRIM_THRESHOLD_": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
        **{k: dask.config.get(k) for k in QUIET_CLUSTER},
    }


def test_the_embedded_clusters_workers_run_without_malloc_trimming_and_quiet_monitors(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """What local_cluster promises, read inside the worker process (not from our own config),
    for the first worker and for one the nanny starts again, also in a process where an earlier
    Dask cluster left MALLOC_TRIM_THRESHOLD_ behind (a nanny writes it into its own process's
    environment); that value is put back after."""
    import os

    from distributed import Client

    from weldopt.study.runner import local_cluster

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    seen = []
    with local_cluster(1) as cluster, Client(cluster) as client:
        seen.append(next(iter(client.run(_worker_settings).values())))
        pid = next(iter(client.run(os.getpid).values()))
        client.restart()  # the nanny starts its worker again, as after a worker died
        assert next(iter(client.run(os.getpid).values())) != pid
        seen.append(next(iter(client.run(_worker_settings).values())))
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == "65536"  # put back after the cluster
    for got in seen:  # the first worker and the restarted one
        assert got["MALLOC_TRIM_THRESHOLD_"] is None  # Dask's nanny sets it to 65536 by default
        assert got["OMP_NUM_THREADS"] == "1"  # Dask's other settings are kept
        assert got["distributed.worker.profile.enabled"] is False
        for k in (
            "admin.tick.interval",
            "admin.system-monitor.interval",
            "worker.memory.monitor-interval",
        ):
            assert got[f"distributed.{k}"] == "1s"


def test_the_embedded_cluster_serves_no_dashboard_and_takes_no_fixed_port() -> None:
    """Another program (or another study's cluster) on Dask's dashboard port 8787: the embedded
    cluster warns nothing ('Port 8787 is already in use' on stderr, before): its scheduler's
    HTTP server (which distributed always starts) takes a free port."""
    import socket
    import warnings

    from weldopt.study.runner import local_cluster

    held = socket.socket()
    held.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        held.bind(("127.0.0.1", 8787))
        held.listen()
    except OSError:  # already taken by someone else: the same situation
        pass
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with local_cluster(1) as cluster:
                port = cluster.scheduler_info["services"]["dashboard"]  # its HTTP server's
    finally:
        held.close()
    assert not [w for w in caught if "8787" in str(w.message)] and port != 8787


def test_ctrl_c_in_the_terminal_stops_the_study_with_one_line_and_keeps_what_finished(
    tmp_path: Path,
) -> None:
    """SIGINT to the whole process group, as a terminal sends it (the client and its embedded
    workers): one 'interrupted' line and status 130, no worker's traceback, the finished chunks
    kept and the user's own file untouched, no worker process left behind."""
    import os
    import signal
    import subprocess
    import sys

    (tmp_path / "job.toml").write_text(TASK.format(y_end=0.2, speed=0.1))
    study = tmp_path / "study.toml"
    study.write_text(
        'task = "job.toml"\n[[sweep]]\nkey = "seam.points[1][1]"\n'
        'range = [0.0, 0.25, 12]\n[[sweep]]\nkey = "seam.speed"\nrange = [0.05, 0.1, 10]\n'
    )
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    cmd = [sys.executable, "-m", "weldopt", "study", str(study), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2"], stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 120
        while not list((out / ".weldopt-study").glob("part-*.csv")):
            assert proc.poll() is None and time.monotonic() < deadline, "no chunk finished"
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "weldopt study: interrupted" in err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert (out / "notes.txt").read_text() == "mine"
    done = len(_rows(out / "study.csv"))
    assert 1 <= done < 120
    # no worker left running: they notice their parent is gone and end
    deadline = time.monotonic() + 30
    with pytest.raises(ProcessLookupError):
        while time.monotonic() < deadline:
            os.killpg(proc.pid, 0)
            time.sleep(0.1)


def test_a_jobs_failing_seam_is_named_in_its_row(tmp_path: Path) -> None:
    """study.csv's ``seam`` column names the failing seam of a job (it was an index before)."""
    import tomllib

    import weldopt.study.point as point
    from weldopt.resources import example_path

    text = (example_path().parent / "job_shelf.toml").read_text()
    far = text.replace(
        "points = [[0.8, -0.15, 0.28], [0.8, 0.15, 0.28]]",
        "points = [[1.8, -0.15, 0.28], [1.8, 0.15, 0.28]]",  # the upper seam: out of reach
    )
    assert far != text
    f = tmp_path / "job.toml"
    f.write_text(far)
    row = point.evaluate_point(tomllib.loads(far), f)
    assert row["status"] == "unreachable", row["reason"]
    assert row["seam"] == "upper" and "'upper'" in row["reason"]
    with pytest.raises(WeldoptError) as ei:
        plan_task(load_task(f))
    assert ei.value.seam == "upper"
