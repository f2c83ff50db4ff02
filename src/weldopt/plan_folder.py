"""Plan folders: what weldopt owns in them, one writer at a time, and atomic replacement.

A plan folder holds weldopt's visible files (:mod:`weldopt.outputs`) and three hidden ones:

- ``.weldopt-manifest.json`` — the list of the files weldopt wrote there, each with its size
  and SHA-256, and the task and robot files the plan was made from (path and SHA-256). It is
  written last, atomically: it defines which files are the plan. A file with one of weldopt's
  names (:data:`RESERVED`) whose content the manifest does not record is not weldopt's, and
  weldopt refuses to touch it.
- ``.weldopt-lock`` — an advisory ``flock`` held by the one process writing the folder; the
  kernel releases it when that process ends, even by ``kill -9``.
- ``.weldopt-task.toml``, ``.weldopt-robot.toml`` — copies of the task and robot files as
  planned (listed in the manifest like every other file).

A new plan or simulation is written into a staging folder ``DIR/.weldopt-tmp-*`` and swapped in
by :meth:`PlanFolder.commit`: the files it replaces are first moved into the staging folder,
the new ones renamed into place, then the manifest; the staging folder (with the old files) is
removed last. A failure before the manifest's rename puts the old files back. A process killed
during the swap (a few renames) leaves files that do not match the manifest, which readers
detect (:func:`verify_files`), and a staging folder that the next writer removes.

This module is POSIX-only (``fcntl``).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from weldopt._io import TMP_PREFIX, output_error, write_json
from weldopt.errors import InputError, OutputError
from weldopt.plan_files import (
    PATH_CSV,
    PLAN_PLOTS,
    REPORT_JSON,
    SIMULATION_CSV,
    SIMULATION_DEG_CSV,
    SIMULATION_PLOTS,
    TRAJECTORY_CSV,
    TRAJECTORY_DEG_CSV,
    WELD_PLOTS,
)

__all__ = [
    "lock_folder",
    "signals_deferred",
    "MANIFEST",
    "LOCK",
    "TASK_COPY",
    "ROBOT_COPY",
    "TMP_PREFIX",
    "RESERVED",
    "FileEntry",
    "Manifest",
    "Provenance",
    "PlanFolder",
    "open_plan_folder",
    "read_manifest",
    "verify_files",
    "check_sources",
    "foreign_files",
]

MANIFEST = ".weldopt-manifest.json"
"""The manifest: which files in the folder weldopt wrote, and what the plan was made from."""
LOCK = ".weldopt-lock"
"""The advisory lock file of the folder's one writer."""
TASK_COPY = ".weldopt-task.toml"
"""The copy of the task file as planned."""
ROBOT_COPY = ".weldopt-robot.toml"
"""The copy of the robot file as planned."""
MANIFEST_FORMAT = 1
"""Version of the manifest's layout."""

RESERVED = (
    PATH_CSV,
    TRAJECTORY_CSV,
    REPORT_JSON,
    *PLAN_PLOTS,
    *WELD_PLOTS,
    SIMULATION_CSV,
    *SIMULATION_PLOTS,
    TRAJECTORY_DEG_CSV,
    SIMULATION_DEG_CSV,
    TASK_COPY,
    ROBOT_COPY,
    MANIFEST,
)
"""Every name weldopt writes in a plan folder. A file of one of these names that weldopt did not
write (or that was changed since) makes weldopt refuse the folder, unless ``force``."""


@dataclass(frozen=True)
class FileEntry:
    """A file of the manifest.

    Attributes:
        size_bytes: Its size [bytes].
        sha256: The hex SHA-256 of its content.
    """

    size_bytes: int
    sha256: str

    @classmethod
    def of(cls, path: Path) -> FileEntry:
        """Size and hash of the file at ``path``."""
        h = hashlib.sha256()
        size = 0
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
                size += len(chunk)
        return cls(size_bytes=size, sha256=h.hexdigest())


@dataclass(frozen=True)
class Manifest:
    """The content of ``.weldopt-manifest.json``.

    Attributes:
        files: File name -> its entry, for every file weldopt wrote in the folder.
        sources: ``"task"`` and ``"robot"`` -> ``{"file": absolute path, "sha256": ...,
            "copy": name of the copy in the folder}``, for those known.
        weldopt_version: The version that wrote it.
    """

    files: Mapping[str, FileEntry]
    sources: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    weldopt_version: str = ""

    def as_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {
            "written_by": "weldopt",
            "manifest_format": MANIFEST_FORMAT,
            "weldopt_version": self.weldopt_version,
            "files": {
                n: {"size_bytes": e.size_bytes, "sha256": e.sha256}
                for n, e in sorted(self.files.items())
            },
            "sources": {k: dict(v) for k, v in self.sources.items()},
        }

    @classmethod
    def from_dict(cls, data: Any, where: Path) -> Manifest:
        """Parse the JSON form.

        Raises:
            InputError: ``data`` is not a weldopt manifest.
        """
        bad = InputError(f"{where}: not a manifest written by weldopt")
        if not isinstance(data, dict) or data.get("written_by") != "weldopt":
            raise bad
        files, sources = data.get("files"), data.get("sources", {})
        if not isinstance(files, dict) or not isinstance(sources, dict):
            raise bad
        try:
            entries = {
                str(n): FileEntry(size_bytes=int(e["size_bytes"]), sha256=str(e["sha256"]))
                for n, e in files.items()
            }
            srcs = {str(k): {str(a): str(b) for a, b in v.items()} for k, v in sources.items()}
        except (TypeError, KeyError, ValueError, AttributeError):
            raise bad from None
        if any(n not in RESERVED or n == MANIFEST for n in entries):
            raise bad
        return cls(files=entries, sources=srcs, weldopt_version=str(data.get("weldopt_version")))


def read_manifest(folder: str | Path) -> Manifest | None:
    """The folder's manifest, or ``None`` when it has none.

    Raises:
        InputError: The manifest exists but cannot be read or is not weldopt's.
    """
    path = Path(folder) / MANIFEST
    if not os.path.lexists(path):
        return None
    try:
        data = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError) as exc:
        raise InputError(f"{path}: cannot read weldopt's manifest: {exc}") from None
    return Manifest.from_dict(data, path)


def verify_files(folder: str | Path, manifest: Manifest) -> None:
    """Check that every file the manifest lists is in ``folder`` with its recorded content.

    Raises:
        InputError: Files are missing or changed (naming them): the folder was edited, or a
            write was interrupted; the plan cannot be trusted.
    """
    folder = Path(folder)
    missing, changed = [], []
    for name, entry in sorted(manifest.files.items()):
        p = folder / name
        if not p.is_file():
            missing.append(name)
            continue
        try:
            if p.stat().st_size != entry.size_bytes or FileEntry.of(p) != entry:
                changed.append(name)
        except OSError:
            missing.append(name)
    if missing or changed:
        what = "; ".join(
            s
            for s in (
                f"missing: {', '.join(missing)}" if missing else "",
                f"changed since weldopt wrote them: {', '.join(changed)}" if changed else "",
            )
            if s
        )
        raise InputError(
            f"{folder}: its files do not match its manifest {MANIFEST} ({what}); the folder was "
            f"edited, or a write into it was interrupted; re-run 'weldopt plan --out {folder}'"
        )


@dataclass(frozen=True)
class Provenance:
    """The task and robot files a plan is made from, as read when planning started.

    Attributes:
        task_file: The task file (absolute), or ``None`` for a task built in Python.
        task_bytes: Its content when planning started.
        robot_file: The robot file (absolute), or ``None`` for a robot built in Python.
        robot_bytes: Its content when planning started.
    """

    task_file: Path | None
    task_bytes: bytes | None
    robot_file: Path | None
    robot_bytes: bytes | None

    @classmethod
    def of(cls, task: Any) -> Provenance:
        """Read the task's file and its robot's file now (:class:`weldopt.taskfile.Task`)."""

        def snap(p: Any) -> tuple[Path | None, bytes | None]:
            if not p:
                return None, None
            path = Path(p).resolve()
            try:
                return path, path.read_bytes()
            except OSError as exc:
                raise InputError(f"{path}: cannot read it again to record it: {exc}") from None

        tf, tb = snap(task.path)
        rf, rb = snap(getattr(task.robot, "source", None))
        return cls(task_file=tf, task_bytes=tb, robot_file=rf, robot_bytes=rb)

    def changed(self) -> list[Path]:
        """The files whose content differs now from the recorded one (or that are gone)."""
        out = []
        for p, b in ((self.task_file, self.task_bytes), (self.robot_file, self.robot_bytes)):
            if p is None:
                continue
            try:
                same = p.read_bytes() == b
            except OSError:
                same = False
            if not same:
                out.append(p)
        return out

    def copies(self) -> dict[str, bytes]:
        """Copy name -> content."""
        out = {}
        if self.task_bytes is not None:
            out[TASK_COPY] = self.task_bytes
        if self.robot_bytes is not None:
            out[ROBOT_COPY] = self.robot_bytes
        return out

    def as_sources(self) -> dict[str, dict[str, str]]:
        """The manifest's ``sources``."""
        out = {}
        for key, p, b, copy in (
            ("task", self.task_file, self.task_bytes, TASK_COPY),
            ("robot", self.robot_file, self.robot_bytes, ROBOT_COPY),
        ):
            if p is not None and b is not None:
                out[key] = {"file": str(p), "sha256": hashlib.sha256(b).hexdigest(), "copy": copy}
        return out


def _sha256_of(path: Path) -> str | None:
    try:
        return FileEntry.of(path).sha256
    except OSError:
        return None


def check_sources(folder: str | Path, manifest: Manifest, task: Any = None) -> None:
    """Check that the task (and, given the loaded ``task``, its robot) are those planned.

    Args:
        folder: The plan folder.
        manifest: Its manifest.
        task: The task loaded from the recorded task file, to check that it still names the
            recorded robot file; ``None`` checks the files' contents only.

    Raises:
        InputError: A file was edited or removed since planning; the message names it, the
            copy as planned kept in the folder, and the command to re-plan.
    """
    folder = Path(folder)
    task_src = manifest.sources.get("task")
    for key in ("task", "robot"):
        src = manifest.sources.get(key)
        if src is None:
            continue
        recorded = Path(src["file"])
        if key == "robot" and task is not None:
            now = getattr(task.robot, "source", None)
            if now is not None and Path(now).resolve() != recorded:
                raise InputError(
                    f"{folder} was planned with the robot {recorded}; its task now names "
                    f"{Path(now).resolve()}; re-run 'weldopt plan --out {folder}'"
                )
        sha = _sha256_of(recorded)
        if sha == src["sha256"]:
            continue
        state = "is gone" if sha is None else "has changed"
        replan = f"weldopt plan {task_src['file']} --out {folder}" if task_src else "weldopt plan"
        raise InputError(
            f"{recorded} {state} since it was planned into {folder}; weldopt will not mix a "
            f"plan with another {key} than the one it was made from: re-run '{replan}', or "
            f"restore the {key} file as planned from {folder / src['copy']}"
        )


def _stale_manifests(folder: Path) -> list[Manifest]:
    out = []
    for p in folder.glob(f"{TMP_PREFIX}*/{MANIFEST}"):
        with contextlib.suppress(InputError):
            m = read_manifest(p.parent)
            if m is not None:
                out.append(m)
    return out


def _owned(folder: Path) -> tuple[dict[str, set[str]], bool]:
    """Name -> the hashes weldopt recorded for it; and whether the manifest is weldopt's.

    A manifest left in a stale staging folder counts too: its files were being swapped in
    when the writer died.
    """
    owned: dict[str, set[str]] = {}
    try:
        current = read_manifest(folder)
        valid = True
    except InputError:
        current, valid = None, False
    for m in ([current] if current else []) + _stale_manifests(folder):
        for n, e in m.files.items():
            owned.setdefault(n, set()).add(e.sha256)
    return owned, valid


def foreign_files(folder: str | Path, names: Iterable[str] = RESERVED) -> list[str]:
    """Those of ``names`` present in ``folder`` whose content weldopt did not write there.

    A folder (or anything not a regular file) of such a name is foreign too, and so is a
    ``.weldopt-manifest.json`` that is not weldopt's.
    """
    folder = Path(folder)
    owned, manifest_ok = _owned(folder)
    out = []
    for n in names:
        p = folder / n
        if not os.path.lexists(p):
            continue
        if n == MANIFEST:
            if not manifest_ok or not p.is_file() or p.is_symlink():
                out.append(n)
            continue
        if p.is_symlink() or not p.is_file() or _sha256_of(p) not in owned.get(n, set()):
            out.append(n)
    return out


def _refuse_foreign(folder: Path, foreign: list[str]) -> OutputError:
    what = [n if (folder / n).is_file() else f"{n} (not a regular file)" for n in foreign]
    return OutputError(
        f"{folder}: holds {', '.join(what)} that weldopt did not write (or that changed "
        "since); weldopt only replaces its own files, so nothing was changed. Move them away, "
        "choose another --out, or pass --force to let weldopt replace them",
        path=folder,
        files=tuple(foreign),
    )


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold back SIGINT and SIGTERM during a few renames (delivered right after)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "pthread_sigmask"
    ):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


class PlanFolder:
    """A plan folder opened for writing by :func:`open_plan_folder`: locked, checked.

    Attributes:
        path: The folder.
        manifest: Its committed manifest (``None`` while it holds no plan).
        had_plan: Whether it held a plan when opened.
        committed: Whether this writer has committed a new manifest.
    """

    def __init__(self, path: Path, created: list[Path], owned: Iterable[str]) -> None:
        self.path = path
        self.manifest: Manifest | None = None
        with contextlib.suppress(InputError):  # not weldopt's: only reached with ``force``
            self.manifest = read_manifest(path)
        self.had_plan = self.manifest is not None
        self._had_simulation = self.manifest is not None and SIMULATION_CSV in self.manifest.files
        self.committed = False
        self._created = created
        self._owned = set(owned) - {MANIFEST}
        self._staging: list[Path] = []
        self._fresh: Path | None = self._new_staging()

    def _new_staging(self) -> Path:
        try:
            p = Path(tempfile.mkdtemp(prefix=TMP_PREFIX, dir=self.path))
        except OSError as exc:
            raise output_error(self.path, exc) from None
        self._staging.append(p)
        return p

    def stage(self) -> Path:
        """An empty staging folder inside the plan folder, to write the next files into."""
        if self._fresh is not None:
            p, self._fresh = self._fresh, None
            return p
        return self._new_staging()

    def after_failure(self) -> str:
        """What the folder holds after a failure: for the message that reports it."""
        if self.committed:
            return f"{self.path} holds the new plan, written before the failure"
        if self._had_simulation:
            return f"{self.path} still holds the previous plan and its simulation, unchanged"
        if self.had_plan:
            return f"{self.path} still holds the previous plan, unchanged"
        return f"nothing was written to {self.path}"

    def commit(
        self,
        staging: Path,
        *,
        keep: Iterable[str] = (),
        provenance: Provenance | None = None,
    ) -> tuple[Path, ...]:
        """Make the files in ``staging`` (and the kept ones) the folder's plan, in one step.

        Every file weldopt owned in the folder and that is neither staged nor kept is removed
        in the same step (an old plan's simulation, its PNGs).

        Args:
            staging: A folder from :meth:`stage`, holding the new files under their names.
            keep: Names of the current manifest's files that stay, unchanged.
            provenance: The task and robot the files were made from (their copies are added);
                ``None`` keeps the current manifest's sources.

        Returns:
            The paths of the staged files in the folder.

        Raises:
            OutputError: The file system refused a rename; the folder is put back as it was.
        """
        keep = list(keep)
        old = self.manifest
        files: dict[str, FileEntry] = {}
        for n in keep:
            if old is None or n not in old.files:
                raise ValueError(f"cannot keep {n!r}: not in the manifest")
            files[n] = old.files[n]
        try:
            if provenance is not None:
                for n, content in provenance.copies().items():
                    (staging / n).write_bytes(content)
            staged = sorted(
                p.name
                for p in staging.iterdir()
                if p.is_file() and not p.name.startswith(TMP_PREFIX) and p.name != MANIFEST
            )
            for n in staged:
                if n not in RESERVED:
                    raise ValueError(f"{n!r} is not a plan folder file")
                files[n] = FileEntry.of(staging / n)
        except OSError as exc:
            raise output_error(staging, exc) from None
        from weldopt import __version__

        sources = (
            provenance.as_sources()
            if provenance is not None
            else (dict(old.sources) if old is not None else {})
        )
        manifest = Manifest(files=files, sources=sources, weldopt_version=__version__)
        write_json(staging / MANIFEST, manifest.as_dict())
        remove = sorted(self._owned - set(files))
        backup = staging / f"{TMP_PREFIX}old"
        moved: list[str] = []
        placed: list[str] = []
        with signals_deferred():
            try:
                backup.mkdir()
                for n in sorted(set(staged) | set(remove)):
                    if os.path.lexists(self.path / n):
                        os.replace(self.path / n, backup / n)
                        moved.append(n)
                for n in staged:
                    os.replace(staging / n, self.path / n)
                    placed.append(n)
                os.replace(staging / MANIFEST, self.path / MANIFEST)  # the commit point
                self.manifest = manifest
                self.committed = True
                self._owned = set(files)
            except OSError as exc:
                for n in placed:
                    with contextlib.suppress(OSError):
                        os.replace(self.path / n, staging / n)
                for n in moved:
                    with contextlib.suppress(OSError):
                        os.replace(backup / n, self.path / n)
                raise output_error(self.path / (placed[-1] if placed else MANIFEST), exc) from None
            _fsync_dir(self.path)
        _remove(staging)
        return tuple(self.path / n for n in staged)

    def _close(self) -> None:
        """Remove the staging folders; when the folder holds no plan, leave no trace in it."""
        for p in self._staging:
            _remove(p)
        if self.manifest is None:
            with contextlib.suppress(OSError):
                (self.path / LOCK).unlink()
            for d in reversed(self._created):
                with contextlib.suppress(OSError):
                    d.rmdir()  # only when empty


def _check_target(path: Path) -> list[Path]:
    """Refuse a path that cannot be a folder; the folders to create, outermost first."""
    if path.exists():
        if not path.is_dir():
            raise OutputError(f"{path}: is a file, not a folder; choose another --out", path=path)
        return []
    missing = []
    p = path
    while not p.exists():
        if os.path.lexists(p):  # a dangling symlink
            raise OutputError(f"{path}: {p} is a broken symbolic link", path=path)
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if not p.is_dir():
        raise OutputError(
            f"{path}: cannot create this folder: {p} is a file, not a folder", path=path
        )
    return list(reversed(missing))


def lock_folder(folder: Path) -> int:
    """Take the folder's lock without waiting; the file descriptor holding it."""
    import fcntl

    lock = folder / LOCK
    for _ in range(10):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise output_error(lock, exc, "cannot create the lock file") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(
                f"{folder}: another weldopt process is writing this folder (it holds {lock}); "
                "wait for it to finish, or choose another --out",
                path=folder,
            ) from None
        except OSError as exc:
            os.close(fd)
            raise output_error(lock, exc, "cannot lock") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock, follow_symlinks=False).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the file was removed by its previous holder after we opened it: retry
    raise OutputError(f"{folder}: cannot take the lock {lock}", path=folder)


def _clean_debris(folder: Path) -> None:
    for p in folder.glob(f"{TMP_PREFIX}*"):
        _remove(p)


@contextlib.contextmanager
def open_plan_folder(path: str | Path, *, force: bool = False) -> Iterator[PlanFolder]:
    """Open a plan folder for writing: check it, lock it, and clean what a killed run left.

    Nothing is created in a folder that is refused. Otherwise the folder (and its parents) is
    created when missing, ``.weldopt-lock`` is taken for the duration of the ``with`` block, and
    stale ``.weldopt-tmp-*`` files and folders are removed. On leaving the block the staging
    folders are removed; a folder that holds no plan then is left without the lock file, and
    removed when this call created it and it is empty.

    Args:
        path: The folder. It may hold other files than weldopt's: they are left alone.
        force: Replace files with weldopt's names (:data:`RESERVED`) that weldopt did not write.

    Yields:
        The opened folder.

    Raises:
        InputError: ``path`` is empty.
        OutputError: ``path`` is a file or under one; it holds files with weldopt's names that
            weldopt did not write (without ``force``); another process is writing it; or the
            file system refuses (read-only).
    """
    if str(path) == "":
        raise InputError("the output folder is an empty path; give a folder name")
    folder = Path(path)
    to_create = _check_target(folder)
    if not to_create and not force:
        foreign = foreign_files(folder)
        if foreign:
            raise _refuse_foreign(folder, foreign)
    created: list[Path] = []
    try:
        for d in to_create:
            d.mkdir()
            created.append(d)
    except OSError as exc:
        for d in reversed(created):
            with contextlib.suppress(OSError):
                d.rmdir()
        raise output_error(folder, exc, "cannot create the folder") from None
    fd = None
    handle = None
    try:
        fd = lock_folder(folder)
        owned, _ = _owned(folder)
        if not force:
            foreign = foreign_files(folder)  # again, now that no other weldopt writes
            if foreign:
                raise _refuse_foreign(folder, foreign)
        _clean_debris(folder)
        handle = PlanFolder(folder, created, owned)
        yield handle
    finally:
        if handle is not None:
            handle._close()
        elif fd is not None:  # refused once locked: leave no lock file in a non-plan folder
            m = None
            with contextlib.suppress(InputError):
                m = read_manifest(folder)
            if m is None:
                with contextlib.suppress(OSError):
                    (folder / LOCK).unlink()
        if fd is not None:
            os.close(fd)
        if handle is None:
            for d in reversed(created):
                with contextlib.suppress(OSError):
                    d.rmdir()
