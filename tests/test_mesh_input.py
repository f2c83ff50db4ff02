"""Bad mesh files (issue 27 item 2, red team): refused with the file named, before the work.

References: the STL header written by hand, trimesh's own reading, hand geometry.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from weldopt.errors import InputError, WeldoptError
from weldopt.planning.cell import bodies
from weldopt.planning.cell.bodies import load_mesh
from weldopt.planning.cell.solid import MAX_MESH_TRIANGLES


def _stl(
    path: Path, triangles: np.ndarray, header: bytes = b"\0" * 80, count: int | None = None
) -> Path:
    rec = np.zeros(len(triangles), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = triangles
    n = len(rec) if count is None else count
    path.write_bytes(header[:80].ljust(80, b"\0") + n.to_bytes(4, "little") + rec.tobytes())
    return path


def _ball() -> np.ndarray:
    m = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(m.vertices)[m.faces].astype(np.float32)


@pytest.mark.parametrize("header", [b"\0" * 80, b"solid exported by a CAD system"])
def test_a_binary_stl_over_the_ceiling_is_refused_from_its_header(
    tmp_path: Path, header: bytes, monkeypatch: pytest.MonkeyPatch
) -> None:
    n = MAX_MESH_TRIANGLES + 1
    path = tmp_path / "over.stl"
    with path.open("wb") as fh:  # sparse: the size a binary STL of n triangles has
        fh.write(header[:80].ljust(80, b"\0") + n.to_bytes(4, "little"))
        fh.truncate(84 + 50 * n)

    def never(*_a: object, **_k: object) -> None:
        raise AssertionError("the triangles were read")

    monkeypatch.setattr(bodies, "_binary_stl", never)
    monkeypatch.setattr(bodies, "_trimesh_load", never)
    with pytest.raises(
        InputError, match=r"over\.stl has 2,000,001 triangles, more than the ceiling"
    ):
        load_mesh(path)


def test_coordinates_beyond_the_merge_grid_or_the_cell_are_refused(tmp_path: Path) -> None:
    tri = _ball()
    huge = _stl(tmp_path / "huge.stl", tri * np.float32(1e30))
    # why: on the 1e-8 grid as int64 they overflow, and trimesh collapses the 162 vertices
    m = trimesh.load(str(huge), force="mesh")
    assert len(m.vertices) < 162
    with pytest.raises(InputError, match=r"huge\.stl has a vertex coordinate of 1e\+30, beyond"):
        load_mesh(huge)
    obj = tmp_path / "huge.obj"
    obj.write_text("v 0 0 1e30\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(InputError, match=r"huge\.obj has a vertex coordinate"):
        load_mesh(obj)
    v, f = load_mesh(_stl(tmp_path / "big.stl", tri * np.float32(9e10)))  # within the grid
    assert len(f) == len(tri) and len(v) == 162


def test_a_huge_enclosing_mesh_is_refused_by_the_task_reader(tmp_path: Path) -> None:
    from weldopt.taskfile import load_task

    _stl(tmp_path / "huge.stl", _ball() * np.float32(1e30))
    text = (
        Path(__file__).parents[1].joinpath("examples", "job_shelf.toml").read_text()
        + '\n[[obstacle]]\nname = "room"\ntype = "mesh"\nfile = "huge.stl"\ncenter = [0, 0, 0]\n'
    )
    (tmp_path / "job.toml").write_text(text)
    with pytest.raises(
        WeldoptError, match=r"obstacle\[1\]\.file'.*body 'room'.*huge\.stl has a vertex coordinate"
    ):
        load_task(tmp_path / "job.toml")
    _stl(tmp_path / "huge.stl", _ball() * np.float32(5.0))  # 5 km once scaled
    (tmp_path / "job.toml").write_text(text + "scale = 1000.0\n")
    with pytest.raises(
        WeldoptError, match=r"room'.*5000 m from its origin \(scale = 1000\), more than 1000 m"
    ):
        load_task(tmp_path / "job.toml")


def test_a_directory_or_fifo_is_not_a_file_and_never_opened(tmp_path: Path) -> None:
    (tmp_path / "d.stl").mkdir()
    with pytest.raises(InputError, match=r"d\.stl is not a regular file"):
        load_mesh(tmp_path / "d.stl")
    os.mkfifo(tmp_path / "f.stl")  # opening it would wait for a writer
    with pytest.raises(InputError, match=r"f\.stl is not a regular file"):
        load_mesh(tmp_path / "f.stl")
    with pytest.raises(InputError, match=r"gone\.stl does not exist"):
        load_mesh(tmp_path / "gone.stl")


def test_an_unreadable_file_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = _stl(tmp_path / "locked.stl", _ball())

    def denied(self: Path, *_a: object, **_k: object) -> None:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "open", denied)  # root reads a mode-000 file: deny by hand
    with pytest.raises(InputError, match=r"locked\.stl is not readable: Permission denied"):
        load_mesh(path)


def test_a_truncated_binary_stl_says_what_its_header_says(tmp_path: Path) -> None:
    tri = _ball()
    path = _stl(tmp_path / "cut.stl", tri, count=len(tri) + 5)
    assert len(trimesh.load(str(path), force="mesh").faces) == 0  # trimesh reads nothing either
    with pytest.raises(
        InputError,
        match=r"cut\.stl holds no triangles .*header says 325 triangles, 16,334 bytes, but the file has 16,084",
    ):
        load_mesh(path)
