"""Finding and running OpenFOAM binaries; every call is logged in the case folder.

Debian's package (v1912) needs ``WM_PROJECT_DIR=/usr/share/openfoam`` in the environment, or
every binary stops with "Could not find mandatory etc entry 'controlDict'": :func:`environment`
adds it when it is missing and that folder exists.  Open MPI refuses to run as root unless told
it may; the same function allows it (containers and CI often run as root).
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path

DEBIAN_PROJECT_DIR = "/usr/share/openfoam"


class FoamError(RuntimeError):
    """An OpenFOAM step failed; the message carries the tail of its log."""


class FoamInterrupted(FoamError):
    """SIGINT or SIGTERM arrived: the solver was asked to write its fields and stop (see StopRequest)."""

    def __init__(self, message: str, signame: str):
        super().__init__(message)
        self.signame = signame


# The templates' controlDict sets ``OptimisationSwitches { stopAtWriteNowSignal 10; }``: on SIGUSR1
# (10 on Linux) interFoam finishes its time step, writes every field and ends ("End", exit 0).
WRITE_NOW_SIGNAL = signal.SIGUSR1
GRACE_S = 120.0  # how long a solver asked to write and stop may take before it is killed


class StopRequest:
    """While active, SIGINT and SIGTERM do not kill the run.

    If an OpenFOAM binary is running (``run`` registers it as ``child``), the request is passed on as
    WRITE_NOW_SIGNAL (solvers; they write the current time and stop, so ``--resume`` loses nothing)
    or as SIGTERM (utilities); ``run`` then raises :class:`FoamInterrupted`.  Between binaries the
    handler raises :class:`FoamInterrupted` at once.  Only the main thread installs handlers.
    """

    def __init__(self):
        self.signame: str | None = None
        self.child: subprocess.Popen | None = None
        self.graceful = False
        self._old = {}

    def __enter__(self):
        self.install()
        return self

    def install(self) -> None:
        """(Re)install the handlers: gmsh.initialize() resets SIGINT and SIGTERM to their defaults."""
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                old = signal.signal(sig, self._handler)
                self._old.setdefault(sig, old)

    def __exit__(self, *exc):
        for sig, h in self._old.items():
            signal.signal(sig, h)
        return False

    def _handler(self, signum, frame):
        first = self.signame is None
        self.signame = signal.Signals(signum).name
        if self.child is None:
            raise FoamInterrupted(f"interrupted ({self.signame}) between OpenFOAM stages", self.signame)
        if first:
            _signal_group(self.child, WRITE_NOW_SIGNAL if self.graceful else signal.SIGTERM)
        else:  # a second signal: stop now, without waiting for the write
            _signal_group(self.child, signal.SIGKILL)


def _signal_group(proc: subprocess.Popen, sig) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


@dataclass(frozen=True)
class Installation:
    interfoam: str  # path of interFoam
    project_dir: str  # WM_PROJECT_DIR used ("" when the environment already has it)


def find() -> Installation | None:
    """The OpenFOAM installation on PATH, or None."""
    exe = shutil.which("interFoam")
    if exe is None:
        return None
    pdir = os.environ.get("WM_PROJECT_DIR", "")
    if not pdir and os.path.isdir(DEBIAN_PROJECT_DIR):
        pdir = DEBIAN_PROJECT_DIR
    return Installation(exe, pdir)


def missing_message() -> str:
    return ("OpenFOAM not found: interFoam is not on PATH (install Debian's package: "
            "apt-get install openfoam, or `make setup`; or source your OpenFOAM's etc/bashrc)")


def environment() -> dict:
    """os.environ plus WM_PROJECT_DIR (when missing) and Open MPI's run-as-root permission."""
    env = dict(os.environ)
    if not env.get("WM_PROJECT_DIR") and os.path.isdir(DEBIAN_PROJECT_DIR):
        env["WM_PROJECT_DIR"] = DEBIAN_PROJECT_DIR
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")  # 2-core CI machines, hyperthreads
    return env


def tail(path: Path, n: int = 25) -> str:
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(lines[-n:])


def run(args: list[str], case: Path, log: str, np: int = 1, timeout: float | None = None,
        stop: StopRequest | None = None, solver: bool = False) -> float:
    """Run one OpenFOAM binary in ``case`` (``mpirun -np N ... -parallel`` when np > 1).

    Output goes to ``case/log.<log>``; returns the wall time [s].  Raises :class:`FoamError`
    with the log's tail when the command fails, :class:`FoamInterrupted` when ``stop`` saw a
    signal (a ``solver`` is asked to write and stop first).  The binary runs in its own process
    group, so a Ctrl-C at the terminal reaches this process only, which passes it on.
    """
    cmd = list(args)
    if np > 1:
        cmd = ["mpirun", "-np", str(np), *cmd, "-parallel"]
    logfile = Path(case) / f"log.{log}"
    t0 = time.perf_counter()
    with open(logfile, "w") as fh:
        fh.write("# " + " ".join(cmd) + "\n")
        fh.flush()
        env = environment()
        env["PWD"] = str(Path(case).resolve())  # else OpenFOAM warns "PWD is not the cwd()"
        try:
            proc = subprocess.Popen(cmd, cwd=case, stdout=fh, stderr=subprocess.STDOUT, env=env,
                                    start_new_session=True)
        except FileNotFoundError:
            raise FoamError(f"{cmd[0]}: not found on PATH") from None
        if stop is not None:
            stop.install()
            stop.child, stop.graceful = proc, solver
            if stop.signame is not None:  # arrived just before the child existed
                _signal_group(proc, WRITE_NOW_SIGNAL if solver else signal.SIGTERM)
        try:
            _wait(proc, cmd, logfile, timeout, stop, t0)
        finally:
            if stop is not None:
                stop.child = None
            if proc.poll() is None:  # an exception here (or a second Ctrl-C): leave no solver behind
                _signal_group(proc, signal.SIGKILL)
                proc.wait()
    wall = time.perf_counter() - t0
    if stop is not None and stop.signame is not None:
        what = "wrote its fields and stopped" if solver and proc.returncode == 0 else f"stopped (exit {proc.returncode})"
        raise FoamInterrupted(f"interrupted ({stop.signame}): {' '.join(cmd)} {what}; log {logfile}", stop.signame)
    if proc.returncode != 0:
        raise FoamError(f"{' '.join(cmd)} failed (exit {proc.returncode}); log {logfile}, last lines:\n"
                        + tail(logfile))
    return wall


def _wait(proc: subprocess.Popen, cmd: list[str], logfile: Path, timeout: float | None,
          stop: StopRequest | None, t0: float) -> None:
    asked = None  # when the stop request reached the child
    while True:
        try:
            proc.wait(timeout=0.2)
            return
        except subprocess.TimeoutExpired:
            pass
        now = time.perf_counter()
        if stop is not None and stop.signame is not None:
            asked = now if asked is None else asked
            if now - asked > GRACE_S:
                _signal_group(proc, signal.SIGKILL)
        elif timeout is not None and now - t0 > timeout:
            _signal_group(proc, signal.SIGKILL)
            proc.wait()
            raise FoamError(f"{' '.join(cmd)} ran past {timeout:g} s; log: {logfile}")


def version_from_log(path: Path) -> str:
    """OpenFOAM version from a log banner: 'v1912 (patch 200626)', 'v2212', '11', or 'unknown'."""
    try:
        text = Path(path).read_text(errors="replace")[:4000]
    except OSError:
        return "unknown"
    m = re.search(r"OPENFOAM=(\d+)(?:\s+patch=(\d+))?", text)
    if m:
        return f"v{m.group(1)}" + (f" (patch {m.group(2)})" if m.group(2) else "")
    m = re.search(r"Version:\s*(\S+)", text)
    if m:
        return m.group(1)
    m = re.search(r"Build\s*:\s*(\S+)", text)
    return m.group(1) if m else "unknown"


def debian_package_version() -> str:
    """Version of Debian's ``openfoam`` package, or '' when not installed that way."""
    if shutil.which("dpkg-query") is None:
        return ""
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "openfoam"], capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""
