"""What made a run: git revision, package versions, machine, command line (``provenance.json``).

Both solvers write :func:`provenance` and add their own keys (the MPS backend and device; the
OpenFOAM version).  :func:`machine_name` is the CPU's name, used by both benchmarks.
"""
from __future__ import annotations

import importlib
import os
import platform
import socket
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

_REPO = Path(__file__).resolve().parent


def git(*args: str) -> str:
    """``git ARGS`` in the repository holding this package ('' if git or the repository is missing)."""
    try:
        r = subprocess.run(["git", *args], cwd=_REPO, capture_output=True, text=True, timeout=10)
        return r.stdout.strip() if r.returncode == 0 else ""
    except (OSError, subprocess.TimeoutExpired):
        return ""


def machine_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def versions(modules) -> dict:
    """{module: version or None} of the named modules (imported here if they are not yet)."""
    out = {}
    for mod in modules:
        try:
            out[mod] = importlib.import_module(mod).__version__
        except Exception:  # noqa: BLE001 - optional packages: record what is there
            out[mod] = None
    return out


def provenance(argv: list[str] | None, packages=(), **extra) -> dict:
    """The common record: git revision and dirtiness, command line, Python and the ``packages``'
    versions, host, machine, CPU count, start time (local and UTC); ``extra`` keys added last."""
    return {
        "git_revision": git("rev-parse", "HEAD"),
        "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
        "command_line": list(argv) if argv is not None else list(sys.argv),
        "python": platform.python_version(),
        "packages": versions(packages),
        "host": socket.gethostname(),
        "machine": f"{platform.machine()} {platform.processor()}".strip(),
        "cpu": machine_name(),
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **extra,
    }
