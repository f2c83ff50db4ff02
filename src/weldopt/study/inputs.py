"""The files a study's points read, and their SHA-256: the key of a study folder.

A point reads more than the study and task files: the robot file the task names (a TOML robot,
or a URDF with its companion ``<arm>.urdf.toml`` and the meshes of its elements) and the mesh
files of its bodies (``[[obstacle]]`` and ``[workpiece]`` ``file``). :func:`study_inputs` lists
them from the task's data, exactly as the task reader resolves them (a sweep only changes
numbers, so every point reads the same files); their bytes are hashed into the study's digest
(:func:`weldopt.study.sweep.load_study`), so a folder planned with other inputs is refused
(:mod:`weldopt.study.runner`, naming the files that changed). :func:`changed_inputs` is what a
worker checks before and after each chunk, so that an edit while a study runs never mixes the
rows of two robots either.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from weldopt.errors import InputError

__all__ = [
    "study_inputs",
    "file_digest",
    "changed_inputs",
    "check_inputs",
    "digest_of",
    "describe_changes",
    "absolute_refs",
    "InputsChanged",
    "MISSING",
]

MISSING = "missing"
"""The digest recorded for an input that does not exist (the points then fail on it)."""

_MESH = re.compile(r"""<mesh\b[^>]*?\bfilename\s*=\s*["']([^"']+)["']""", re.IGNORECASE)
_SEEN: dict[tuple[str, int, int, int], str] = {}  # (path, inode, size, mtime) -> digest


class InputsChanged(InputError):
    """A file a study's points read changed while the study ran (raised on a worker)."""


def file_digest(path: Path) -> str:
    """The SHA-256 of a file's bytes (:data:`MISSING` when it cannot be read).

    Kept per process by the file's inode, size and modification time, so that a worker's check
    of every chunk does not read unchanged meshes again.
    """
    try:
        st = path.stat()
    except OSError:
        return MISSING
    key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    found = _SEEN.get(key)
    if found is not None:
        return found
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return MISSING
    if len(_SEEN) > 256:
        _SEEN.clear()
    _SEEN[key] = h.hexdigest()
    return _SEEN[key]


def _robot_file(ref: str, task_path: Path) -> Path | None:
    """The robot file a task's ``robot`` names, as the task reader resolves it."""
    from weldopt.resources import bundled_robots, robot_path

    candidate = Path(ref) if Path(ref).is_absolute() else task_path.parent / ref
    if candidate.suffix or candidate.exists():
        return candidate.resolve()
    if "/" not in ref and ref in bundled_robots():
        return robot_path(ref).resolve()
    return None


def _urdf_meshes(urdf: Path) -> Iterator[Path]:
    """The mesh files a URDF's ``<mesh filename=...>`` elements name (that exist)."""
    from weldopt.kinematics.urdf_collision import _package_dirs

    try:
        text = urdf.read_text(errors="replace")
    except OSError:
        return
    for name in dict.fromkeys(_MESH.findall(text)):
        if name.startswith("package://"):
            rest = name.removeprefix("package://")
            options = [Path(d) / rest for d in _package_dirs(urdf)]
        else:
            ref = Path(name.removeprefix("file://"))
            options = [ref if ref.is_absolute() else urdf.parent / ref]
        yield next((p for p in options if p.is_file()), options[0]).resolve()


def _bodies(data: Mapping[str, Any]) -> Iterator[dict]:
    """The body tables of a task's data that may name a file: ``[workpiece]``, ``[[obstacle]]``."""
    wp = data.get("workpiece")
    if isinstance(wp, dict):
        yield wp
    obstacles = data.get("obstacle")
    if isinstance(obstacles, list):
        yield from (t for t in obstacles if isinstance(t, dict))


def _body_file(table: Mapping[str, Any], task_path: Path) -> Path | None:
    ref = table.get("file")
    if not isinstance(ref, str) or not ref:
        return None
    p = Path(ref)
    return (p if p.is_absolute() else task_path.parent / p).resolve()


def study_inputs(task_data: Mapping[str, Any], task_path: Path) -> dict[str, Path]:
    """The files a point of this task reads besides the task file, by what they are.

    Returns:
        ``{"robot file": path, "robot companion file": path, "robot mesh": path, "mesh of
        obstacle 'wall'": path, ...}`` (the robot's when the task names one), in a fixed order.
    """
    out: dict[str, Path] = {}
    ref = task_data.get("robot")
    robot = _robot_file(ref, task_path) if isinstance(ref, str) else None
    if robot is not None:
        out["robot file"] = robot
        if robot.suffix.lower() == ".urdf":
            from weldopt.kinematics.urdf_write import companion_path

            out["robot companion file"] = companion_path(robot)
            for i, mesh in enumerate(_urdf_meshes(robot)):
                out[f"robot mesh {i + 1}"] = mesh
    for i, t in enumerate(_bodies(task_data)):
        f = _body_file(t, task_path)
        if f is not None:
            name = "workpiece" if t is task_data.get("workpiece") else t.get("name", i)
            out[f"mesh of {name!r}"] = f
    return out


def changed_inputs(recorded: Mapping[str, str]) -> list[str]:
    """The files of ``{path: digest}`` whose bytes are no longer those recorded."""
    return [p for p, d in recorded.items() if file_digest(Path(p)) != d]


def check_inputs(recorded: Mapping[str, str]) -> None:
    """Raise :class:`InputsChanged` naming the files of ``recorded`` that changed."""
    changed = changed_inputs(recorded)
    if changed:
        raise InputsChanged(
            f"{', '.join(changed)} changed while the study ran (or differs on a worker's "
            "machine from the client's); its points would mix the old and the new file, so "
            "the study stopped (the points finished before are kept): run it into another "
            "--out to plan it with the edited files"
        )


def absolute_refs(data: dict, task_path: Path) -> dict:
    """The task data with its relative file references (robot, mesh files) made absolute.

    So that the task file of a best point, written elsewhere (``DIR/.weldopt-study/best/``),
    reads the same files. Changes ``data`` in place and returns it.
    """
    ref = data.get("robot")
    if isinstance(ref, str):
        candidate = Path(ref) if Path(ref).is_absolute() else task_path.parent / ref
        if candidate.suffix or candidate.exists():
            data["robot"] = str(candidate.resolve())
    for t in _bodies(data):
        f = _body_file(t, task_path)
        if f is not None:
            t["file"] = str(f)
    return data


def _digest_text(files: Mapping[str, str]) -> str:
    return "".join(f"{k}\0{v}\0" for k, v in files.items())


def digest_of(files: Mapping[str, str]) -> str:
    """One SHA-256 over ``{path: digest}`` (paths and their digests, in order)."""
    return hashlib.sha256(_digest_text(files).encode()).hexdigest()


def describe_changes(old: Mapping[str, str], new: Mapping[str, str]) -> list[tuple[str, str]]:
    """What differs between two ``{path: digest}`` records: ``(path, how)`` for each file."""
    out = []
    for p, d in new.items():
        if p not in old:
            out.append((p, "not an input before"))
        elif old[p] != d:
            out.append((p, "missing now" if d == MISSING else "edited"))
    out += [(p, "no longer an input") for p in old if p not in new]
    return out
