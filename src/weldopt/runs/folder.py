"""Plan folders: what weldopt owns in them, one writer at a time, and atomic replacement.

A plan folder holds weldopt's visible files (:mod:`weldopt.runs.outputs`), the export's files in
``DIR/export/`` (``weldopt export``), and hidden ones:

- ``.weldopt-manifest.json`` — the list of the files weldopt wrote there (the export's too, as
  ``export/<file>``), each with its size and SHA-256, and the task and robot files the plan was
  made from (:mod:`weldopt.runs.manifest`). It is written last, atomically: it defines which
  files are the plan and its export. A file with one of weldopt's names
  (:data:`~weldopt.runs.manifest.RESERVED`, or an export file a manifest records) whose content
  the manifest does not record is not weldopt's, and weldopt refuses to touch it; to
  ``weldopt export``, so is anything in ``DIR/export/`` that no manifest records
  (:func:`export_entries`).
- ``.weldopt-lock`` — an advisory ``flock`` held by the one process writing the folder; the
  kernel releases it when that process ends, even by ``kill -9``.
- ``.weldopt-task.toml``, ``.weldopt-robot.toml`` — copies of the task and robot files as
  planned (listed in the manifest like every other file).

A new plan, simulation or export is written into a staging folder ``DIR/.weldopt-tmp-*`` (the
export's files into its ``export/`` sub-folder) and swapped in by :meth:`PlanFolder.commit`:
the files it replaces are first moved into the staging folder, the new ones renamed into place,
then the manifest; the staging folder (with the old files) is removed last. A failure before
the manifest's rename puts the old files back. A process killed during the swap (a few renames)
leaves files that do not match the manifest, which readers detect
(:func:`~weldopt.runs.manifest.verify_files`), and a staging folder from which the next writer,
first of all, rolls the commit back or forward (:mod:`weldopt.runs.recovery`).

This module is POSIX-only (``fcntl``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

from weldopt._io import TMP_PREFIX, output_error, write_json
from weldopt.errors import InputError, OutputError
from weldopt.runs.files import EXPORT_DIR, SIMULATION_CSV
from weldopt.runs.manifest import (
    MANIFEST,
    RESERVED,
    FileEntry,
    Manifest,
    Provenance,
    export_file,
    file_sha256,
    is_plan_file,
    read_manifest,
    verify_files,
)
from weldopt.runs.recovery import BACKUP, recover, remove_path

__all__ = [
    "lock_folder",
    "signals_deferred",
    "LOCK",
    "TMP_PREFIX",
    "PlanFolder",
    "open_plan_folder",
    "foreign_files",
    "foreign_error",
    "export_entries",
    "REPLACE_ADVICE",
]

LOCK = ".weldopt-lock"
"""The advisory lock file of the folder's one writer."""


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


def foreign_files(folder: str | Path, names: Iterable[str] | None = None) -> list[str]:
    """Those of ``names`` present in ``folder`` whose content weldopt did not write there.

    A folder (or anything not a regular file) of such a name is foreign too, and so is a
    ``.weldopt-manifest.json`` that is not weldopt's.

    Args:
        folder: The plan folder.
        names: Names relative to it; ``None``: every name a writer may replace or remove —
            :data:`~weldopt.runs.manifest.RESERVED`, and the export files a manifest records.
    """
    folder = Path(folder)
    owned, manifest_ok = _owned(folder)
    if names is None:
        names = [*RESERVED, *sorted(set(owned) - set(RESERVED))]
    out = []
    for n in names:
        p = folder / n
        if not os.path.lexists(p):
            continue
        if n == MANIFEST:
            if not manifest_ok or not p.is_file() or p.is_symlink():
                out.append(n)
            continue
        if p.is_symlink() or not p.is_file() or file_sha256(p) not in owned.get(n, set()):
            out.append(n)
    return out


def export_entries(folder: str | Path) -> list[str]:
    """Everything in ``folder/export/``, as manifest names (``export/<name>``).

    ``["export"]`` when ``folder/export`` is there but is not a folder (a file, a symbolic
    link): then it is not weldopt's either.
    """
    export = Path(folder) / EXPORT_DIR
    if not os.path.lexists(export):
        return []
    if export.is_symlink() or not export.is_dir():
        return [EXPORT_DIR]
    try:
        return sorted(export_file(p.name) for p in export.iterdir())
    except OSError as exc:
        raise output_error(export, exc, "cannot list") from None


REPLACE_ADVICE = "Move them away, choose another --out, or pass --force to let weldopt replace them"
"""The advice of :func:`foreign_error` for ``plan`` and ``simulate`` (which have ``--force``)."""


def foreign_error(folder: Path, foreign: list[str], advice: str = REPLACE_ADVICE) -> OutputError:
    """The refusal of a folder holding ``foreign`` files (:func:`foreign_files`), naming them."""
    what = [n if (folder / n).is_file() else f"{n} (not a regular file)" for n in foreign]
    return OutputError(
        f"{folder}: holds {', '.join(what)} that weldopt did not write (or that changed "
        f"since); weldopt only replaces its own files, so nothing was changed. {advice}",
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
        self._intact = True
        if self.manifest is not None:
            try:
                verify_files(path, self.manifest)
            except InputError:
                self._intact = False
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
        if not self._intact:
            return f"{self.path} holds a plan whose files do not match its manifest, as before"
        if self._had_simulation:
            return f"{self.path} still holds the previous plan and its simulation, unchanged"
        if self.had_plan:
            return f"{self.path} still holds the previous plan, unchanged"
        return f"nothing was written to {self.path}"

    def refuse_foreign(self, names: Iterable[str], advice: str = REPLACE_ADVICE) -> None:
        """Refuse, changing nothing, when any of ``names`` is not weldopt's (:func:`foreign_files`).

        Args:
            names: Names in the folder (e.g. :func:`export_entries`).
            advice: The end of the message: what the user can do.

        Raises:
            OutputError: Naming the folder and the foreign files.
        """
        foreign = foreign_files(self.path, names)
        if foreign:
            raise foreign_error(self.path, foreign, advice)

    def commit(
        self,
        staging: Path,
        *,
        keep: Iterable[str] = (),
        provenance: Provenance | None = None,
    ) -> tuple[Path, ...]:
        """Make the files in ``staging`` (and the kept ones) the folder's plan, in one step.

        Every file weldopt owned in the folder and that is neither staged nor kept is removed
        in the same step (an old plan's simulation, its PNGs, its export); an ``export/`` folder
        left empty goes too.

        Args:
            staging: A folder from :meth:`stage`, holding the new files under their names, the
                export's in its sub-folder ``export/``.
            keep: Names of the current manifest's files that stay, unchanged.
            provenance: The task and robot the files were made from (their copies are added);
                ``None`` keeps the current manifest's sources.

        Returns:
            The paths of the staged files in the folder.

        Raises:
            OutputError: ``DIR/export`` is not a folder, or the file system refused a rename;
                the folder is put back as it was.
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
            staged = _staged_names(staging)
            for n in staged:
                if not is_plan_file(n):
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
        subdirs = sorted({n.rpartition("/")[0] for n in [*staged, *remove] if "/" in n})
        for d in subdirs:
            p = self.path / d
            if os.path.lexists(p) and (p.is_symlink() or not p.is_dir()):
                raise OutputError(
                    f"{p}: is not a folder (weldopt writes its {d} files there); move it away",
                    path=self.path,
                    files=(d,),
                )
        backup = staging / BACKUP
        made: list[Path] = []
        moved: list[str] = []
        placed: list[str] = []
        with signals_deferred():
            try:
                backup.mkdir()
                for d in subdirs:
                    (backup / d).mkdir(parents=True)
                    if not os.path.lexists(self.path / d) and any(
                        n.startswith(f"{d}/") for n in staged
                    ):
                        (self.path / d).mkdir()
                        made.append(self.path / d)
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
                for p in reversed(made):
                    with contextlib.suppress(OSError):
                        p.rmdir()
                raise output_error(self.path / (placed[-1] if placed else MANIFEST), exc) from None
            for d in subdirs:
                _fsync_dir(self.path / d)
            _fsync_dir(self.path)
        remove_path(staging)
        for d in subdirs:  # an export folder whose files all went
            if not any(n.startswith(f"{d}/") for n in files):
                with contextlib.suppress(OSError):
                    (self.path / d).rmdir()  # only when empty
        return tuple(self.path / n for n in staged)

    def _close(self) -> None:
        """Remove the staging folders; when the folder holds no plan, leave no trace in it."""
        for p in self._staging:
            remove_path(p)
        if self.manifest is None:
            with contextlib.suppress(OSError):
                (self.path / LOCK).unlink()
            for d in reversed(self._created):
                with contextlib.suppress(OSError):
                    d.rmdir()  # only when empty


def _staged_names(staging: Path) -> list[str]:
    """The files in a staging folder, as manifest names (the export's as ``export/<name>``)."""
    names = [
        p.name
        for p in staging.iterdir()
        if p.is_file() and not p.name.startswith(TMP_PREFIX) and p.name != MANIFEST
    ]
    export = staging / EXPORT_DIR
    if export.is_dir() and not export.is_symlink():
        names += [export_file(p.name) for p in export.iterdir() if p.is_file()]
    return sorted(names)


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
                "wait for it to finish, or write into another folder",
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


@contextlib.contextmanager
def open_plan_folder(
    path: str | Path, *, force: bool = False, advice: str = REPLACE_ADVICE
) -> Iterator[PlanFolder]:
    """Open a plan folder for writing: check it, lock it, and recover what a killed run left.

    Nothing is created in a folder that is refused. Otherwise the folder (and its parents) is
    created when missing, ``.weldopt-lock`` is taken for the duration of the ``with`` block, and,
    before anything else, what a killed writer left is recovered
    (:func:`weldopt.runs.recovery.recover`: an interrupted commit rolled back or forward, stale
    ``.weldopt-tmp-*`` files and folders removed). On leaving the block the staging
    folders are removed; a folder that holds no plan then is left without the lock file, and
    removed when this call created it and it is empty.

    Args:
        path: The folder. It may hold other files than weldopt's: they are left alone.
        force: Replace files with weldopt's names (:data:`~weldopt.runs.manifest.RESERVED`,
            the export files a manifest records) that weldopt did not write.
        advice: The end of a refusal's message (:data:`REPLACE_ADVICE` names ``--force``: a
            command without it passes its own).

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
            raise foreign_error(folder, foreign, advice)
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
        recover(folder)  # what a killed writer left: rolled back or forward, first of all
        owned, _ = _owned(folder)
        if not force:
            foreign = foreign_files(folder)  # again, now that no other weldopt writes
            if foreign:
                raise foreign_error(folder, foreign, advice)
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
