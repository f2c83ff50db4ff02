"""Recovery of a plan folder whose writer was killed (``kill -9``, power loss) during its commit.

:meth:`weldopt.runs.folder.PlanFolder.commit` swaps a staging folder ``DIR/.weldopt-tmp-*`` in
with a few renames, in this order:

1. the new manifest is written into the staging folder (``staging/.weldopt-manifest.json``);
2. the backup folder ``staging/.weldopt-tmp-old/`` is made (:data:`BACKUP`);
3. every file being replaced or dropped is moved from ``DIR`` into the backup;
4. every new file is moved from the staging folder into ``DIR``;
5. the new manifest is renamed over ``DIR/.weldopt-manifest.json`` — **the commit point**;
6. the staging folder, with the old files in its backup, is removed.

A staging folder that a dead writer left is read back by :func:`recover`, under the folder's
lock, before a writer does anything else, and the folder is brought back to one complete plan:

- no backup folder: the commit never began (the run died planning, or before step 2); nothing in
  ``DIR`` changed, the staging folder is removed;
- a backup folder and the new manifest still in the staging folder: the commit point was not
  passed, ``DIR/.weldopt-manifest.json`` is still the old one: **rolled back** — the backup's
  files are moved back into place and the new files placed beside them (those the staging
  manifest records and the old manifest does not) are removed; the folder holds the old plan;
- a backup folder and no manifest in the staging folder: the new manifest was renamed into
  ``DIR``, after every new file was placed: **rolled forward** — the new plan is complete; the
  staging folder and the old files are removed.

So the folder's manifest always decides: no run removes a file that the manifest in force
records, and the previous plan is never deleted while it is still the folder's plan.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

from weldopt._io import TMP_PREFIX, output_error
from weldopt.errors import InputError
from weldopt.runs.files import COMMIT_BACKUP, EXPORT_DIR
from weldopt.runs.manifest import MANIFEST, Manifest, file_sha256, read_manifest

__all__ = ["BACKUP", "recover", "remove_path"]

BACKUP = COMMIT_BACKUP
"""The folder, inside a staging folder, that receives the files a commit replaces."""


def remove_path(path: Path) -> None:
    """Remove a file or a folder tree; nothing when it is gone."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def _manifest(folder: Path) -> Manifest | None:
    try:
        return read_manifest(folder)
    except InputError:
        return None


def _roll_back(folder: Path, staging: Path, backup: Path) -> None:
    """Put the backup's files back; remove the new files that have no old counterpart."""
    old = _manifest(folder)
    new = _manifest(staging)
    restored = set()
    for p in sorted(backup.rglob("*")):
        if p.is_dir() and not p.is_symlink():
            continue
        rel = p.relative_to(backup).as_posix()
        dst = folder / rel
        try:
            if dst.parent != folder and not dst.parent.is_dir():
                dst.parent.mkdir(parents=True)
            os.replace(p, dst)
        except OSError as exc:
            raise output_error(dst, exc, "cannot put back the previous plan's file") from None
        restored.add(rel)
    if new is not None:
        for n, e in new.files.items():
            if n in restored:
                continue
            if old is not None and n in old.files and old.files[n].sha256 == e.sha256:
                continue  # kept, or the same bytes as the old plan's
            p = folder / n
            if p.is_file() and not p.is_symlink() and file_sha256(p) == e.sha256:
                try:
                    p.unlink()
                except OSError as exc:
                    raise output_error(p, exc, "cannot remove a half-committed file") from None


def recover(folder: str | Path) -> list[str]:
    """Finish or undo what a killed writer left in ``folder`` (see the module's rules).

    Call it holding the folder's lock. Temporary files and staging folders of runs that died
    before their commit began are removed; an interrupted commit is rolled back (the commit
    point not passed) or forward (passed), then its staging folder removed.

    Returns:
        What was done, one line per interrupted commit (for a progress line; may be empty).

    Raises:
        OutputError: The file system refused a rename; the staging folder is then kept, so
            that nothing of the previous plan is lost.
    """
    folder = Path(folder)
    done = []
    for p in sorted(folder.glob(f"{TMP_PREFIX}*")):
        backup = p / BACKUP
        if p.is_dir() and not p.is_symlink() and backup.is_dir() and not backup.is_symlink():
            if os.path.lexists(p / MANIFEST):
                _roll_back(folder, p, backup)
                done.append(f"{folder}: rolled back a commit that was interrupted")
            else:
                done.append(f"{folder}: completed a commit that was interrupted")
        remove_path(p)
    export = folder / EXPORT_DIR
    m = _manifest(folder)
    if done and export.is_dir() and not export.is_symlink():
        if m is None or not any(n.startswith(f"{EXPORT_DIR}/") for n in m.files):
            with contextlib.suppress(OSError):
                export.rmdir()  # only when empty: one the killed commit made
    return done
