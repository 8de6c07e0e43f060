"""Run folders: preparation, the lock that keeps a second run out, and atomic JSON files.

A run folder (SPEC 6) is written by one run at a time.  While a run (or a ``--resume``) writes it,
the folder holds ``.lock``: the holder's process id, host and start time, and an exclusive
``fcntl.flock`` on that file held for the whole run.  The kernel drops the flock when the holder
dies, however it dies (SIGKILL included), so:

* a second run into the folder, with or without ``--force``, finds the flock taken and refuses with
  :class:`RunFolderLocked`, one line naming the holder's pid;
* a ``.lock`` whose flock nobody holds is stale (its process died without cleaning up): the next run
  takes it over and says so through ``warn``.

The holder removes ``.lock`` when it is done.  After taking the flock the file's inode is checked
against the path's: a holder that removed the file between another process's open and flock
leaves that process holding a lock on a deleted file, which it then drops and retries.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import socket
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

LOCK_NAME = ".lock"


class RunFolderError(RuntimeError):
    """The run folder cannot be used as asked (exists, is a file, is locked): an input mistake."""


class RunFolderLocked(RunFolderError):
    """Another live process holds the run folder's lock."""


def write_json(path: str | Path, obj: dict) -> None:
    """Write ``obj`` as JSON atomically: a temporary file in the same folder, flushed, then renamed
    over ``path`` (a reader never sees half a file; a crash leaves the old one)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as fh:
        fh.write(json.dumps(obj, indent=2, default=float) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class RunLock:
    """The exclusive lock of one run folder (see the module docstring).  Use :meth:`acquire` /
    :meth:`release`, or the context manager :func:`locked`."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self._fd: int | None = None

    @staticmethod
    def read(path: Path) -> dict:
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            return {}

    def acquire(self, warn: Callable[[str], None] | None = None) -> "RunLock":
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                h = self.read(self.path)
                raise RunFolderLocked(
                    f"run folder {str(self.folder)!r} is in use by pid {h.get('pid', '?')} on {h.get('host', '?')} "
                    f"(since {h.get('started', '?')}; lock {self.path}); wait for that run to end or choose another --out"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the previous holder removed the file after our open: retry on the new one
                os.close(fd)
                continue
            old = os.read(fd, 4096)
            if old.strip() and warn is not None:
                try:
                    h = json.loads(old)
                except ValueError:
                    h = {}
                warn(f"taking over the stale lock of {self.folder} (pid {h.get('pid', '?')} on {h.get('host', '?')}, "
                     f"started {h.get('started', '?')}: that process is gone)")
            me = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
            os.fsync(fd)
            self._fd = fd
            return self
        raise RunFolderError(f"cannot lock {self.path}: it keeps being replaced")

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.path)  # while still holding the flock: nobody else can be mid-takeover
        except FileNotFoundError:
            pass
        os.close(self._fd)
        self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None


def check_out(out: str | Path, force: bool) -> None:
    """Refuse ``--out`` that is a file, or a non-empty folder without ``force``.  Writes nothing."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunFolderError(f"--out {out}: exists and is not a folder")
    if not force and out.is_dir() and any(p.name != LOCK_NAME for p in out.iterdir()):
        raise RunFolderError(f"--out {out}: run folder exists and is not empty; use --force to replace "
                             f"its contents or choose another --out")


def prepare(out: str | Path, force: bool) -> Path:
    """Make ``out`` an empty run folder: new, or emptied when ``force`` (the lock file is kept)."""
    out = Path(out)
    check_out(out, force)
    if out.is_dir():
        for p in out.iterdir():
            if p.name == LOCK_NAME:
                continue
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out


@contextmanager
def locked(folder: str | Path, warn: Callable[[str], None] | None = None) -> Iterator[Path]:
    """Hold the lock of an existing run folder (a ``--resume``) for the ``with`` block."""
    folder = Path(folder)
    lock = RunLock(folder).acquire(warn)
    try:
        yield folder
    finally:
        lock.release()


@contextmanager
def new_run_folder(out: str | Path, force: bool, warn: Callable[[str], None] | None = None) -> Iterator[Path]:
    """A run folder for a new run, locked for the ``with`` block: the lock is taken first (so a
    second run, ``--force`` or not, is refused while the first writes), then the folder is checked
    and emptied (:func:`prepare`).  A refused run leaves the folder's contents as they were."""
    out = Path(out)
    check_out(out, force=True)  # a file at --out: refuse before creating anything
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        lock = RunLock(out).acquire(warn)
    except RunFolderError:
        if created:
            _rmdir_quietly(out)
        raise
    try:
        try:
            prepare(out, force)
        except RunFolderError:
            lock.release()
            lock = None
            raise
        yield out
    finally:
        if lock is not None:
            lock.release()


def _rmdir_quietly(p: Path) -> None:
    try:
        p.rmdir()
    except OSError:
        pass


# --------------------------------------------------------------------------- motion table
MOTION_TABLE = "motion_table.csv"


def keep_motion_table(motion, run_dir: str | Path) -> dict | None:
    """A run driven by a motion table (``motion.kind = "table"``) keeps a copy of it in its folder,
    ``motion_table.csv``, so the run stays traceable (and readable by the judge) if the original moves
    or changes.  Returns {"source", "copy", "sha256"} for provenance.json; None for a sine."""
    import hashlib

    if getattr(motion, "kind", "sine") != "table":
        return None
    data = Path(motion.table).read_bytes()
    dest = Path(run_dir) / MOTION_TABLE
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, dest)
    return {"source": str(motion.table), "copy": MOTION_TABLE, "sha256": hashlib.sha256(data).hexdigest()}


def with_kept_table(config: dict, run_dir: str | Path) -> dict:
    """A run folder's configuration dictionary whose ``motion.table`` no longer exists where it was
    read: pointed at the folder's own copy (``keep_motion_table``) when there is one."""
    m = config.get("motion") if isinstance(config, dict) else None
    if not (isinstance(m, dict) and m.get("kind") == "table" and isinstance(m.get("table"), str)):
        return config
    copy = Path(run_dir) / MOTION_TABLE
    if m["table"] and not Path(m["table"]).exists() and copy.is_file():
        config = {**config, "motion": {**m, "table": str(copy)}}
    return config


def check_kept_table(motion, run_dir: str | Path) -> None:
    """Before a resume: the motion table must still be the one the run started with (the sha256 in
    provenance.json); RunFolderError (one line) if it changed."""
    import hashlib

    if getattr(motion, "kind", "sine") != "table":
        return
    try:
        kept = json.loads((Path(run_dir) / "provenance.json").read_text()).get("motion_table") or {}
    except (OSError, ValueError):
        kept = {}
    if not kept.get("sha256"):
        return
    now = hashlib.sha256(Path(motion.table).read_bytes()).hexdigest()
    if now != kept["sha256"]:
        raise RunFolderError(f"motion.table = {str(motion.table)!r} changed since this run started (sha256 "
                             f"{now[:12]}..., the run's copy {MOTION_TABLE} has {kept['sha256'][:12]}...): "
                             "restore it or start a new run")
