"""Run-folder lock (issue 14 item 8) with real processes, and atomic JSON.

A holder process takes the lock of a folder and waits; a second process -- another holder, an
``mps run`` with or without ``--force``, an ``mps run --resume``, a ``foam_cases run`` -- must refuse
with one line naming the holder's pid and exit 2, leaving the folder's files untouched.  A holder
killed with SIGKILL leaves a stale lock that the next run takes over, with a message."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sloshcase import rundir

HOLD = """
import sys, time
from sloshcase import rundir
with rundir.new_run_folder(sys.argv[1], force=True, warn=lambda m: print("WARN", m, flush=True)):
    open(sys.argv[1] + "/forces.csv", "w").write("held\\n")
    print("LOCKED", flush=True)
    time.sleep(float(sys.argv[2]))
print("RELEASED", flush=True)
"""
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _holder(folder: Path, seconds: float = 60.0) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(folder), str(seconds)], stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert line.startswith("LOCKED"), line
    return p


def _stop(p: subprocess.Popen) -> None:
    p.kill()
    p.wait(timeout=30)


def test_second_holder_refused_naming_pid_then_free_after_release(tmp_path):
    run = tmp_path / "run"
    p = _holder(run, 2.0)
    try:
        with pytest.raises(rundir.RunFolderLocked, match=rf"in use by pid {p.pid} "):
            with rundir.new_run_folder(run, force=True):
                pass
        assert (run / "forces.csv").read_text() == "held\n"  # --force did not clear a folder in use
        with pytest.raises(rundir.RunFolderLocked, match=rf"pid {p.pid}"):
            with rundir.locked(run):
                pass
    finally:
        assert p.stdout.readline().startswith("RELEASED")
        p.wait(timeout=30)
    assert not (run / rundir.LOCK_NAME).exists()  # the holder removed its lock
    with rundir.new_run_folder(run, force=True) as d:  # free again
        assert (d / rundir.LOCK_NAME).is_file() and not (d / "forces.csv").exists()


def test_stale_lock_of_a_killed_process_is_taken_over_with_a_message(tmp_path):
    run = tmp_path / "run"
    p = _holder(run)
    os.kill(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    lock = json.loads((run / rundir.LOCK_NAME).read_text())
    assert lock["pid"] == p.pid  # left behind by the dead holder
    said = []
    with rundir.locked(run, warn=said.append):
        assert json.loads((run / rundir.LOCK_NAME).read_text())["pid"] == os.getpid()
    assert len(said) == 1 and f"stale lock" in said[0] and f"pid {p.pid}" in said[0], said


@pytest.mark.parametrize("extra", [[], ["--force"]])
def test_mps_run_into_a_locked_folder_exits_2_naming_the_holder(tmp_path, extra):
    run = tmp_path / "run"
    p = _holder(run)
    try:
        r = subprocess.run([sys.executable, "-m", "mps", "run", "hydrostatic_cylinder", "--dx", "0.047",
                            "--t-end", "0.01", "--out", str(run), "--quiet", *extra],
                           capture_output=True, text=True, timeout=300, env=ENV)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and f"pid {p.pid}" in lines[0], r.stderr
        assert (run / "forces.csv").read_text() == "held\n"
        (run / "config.toml").write_text('case = "hydrostatic_cylinder"\n')
        r = subprocess.run([sys.executable, "-m", "mps", "run", "--resume", str(run), "--quiet"],
                           capture_output=True, text=True, timeout=300, env=ENV)
        assert r.returncode == 2 and f"pid {p.pid}" in r.stderr, r.stderr  # --resume takes the lock too
    finally:
        _stop(p)


def test_two_real_mps_runs_into_one_folder(tmp_path):
    """The case of issue 14: two `mps run --force --out same`.  The first is paused (SIGSTOP) once it
    holds the folder, so that the second certainly starts while the first writes; the second
    refuses, naming the first's pid, and the first, resumed (SIGCONT), completes alone."""
    run = tmp_path / "run"
    args = [sys.executable, "-m", "mps", "run", "hydrostatic_cylinder", "--dx", "0.047", "--t-end", "0.05",
            "--out", str(run), "--quiet", "--force"]
    first = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        t0 = time.time()
        lock = run / rundir.LOCK_NAME
        # the first has validated and taken the folder: the lock exists *and* names its holder (the
        # file is created, then locked, then written; a SIGSTOP in between left "pid ?" to read)
        while not (lock.exists() and f'"pid": {first.pid}' in lock.read_text()):
            assert first.poll() is None and time.time() - t0 < 120, first.communicate()
            time.sleep(0.01)
        first.send_signal(signal.SIGSTOP)
        second = subprocess.run(args, capture_output=True, text=True, timeout=300, env=ENV)
        first.send_signal(signal.SIGCONT)
        out, err = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"pid {first.pid}" in lines[0], second.stderr
    assert first.returncode == 0, err
    assert json.loads((run / "summary.json").read_text())["status"] == "completed"
    assert not (run / rundir.LOCK_NAME).exists()


def test_foam_run_into_a_locked_folder_exits_2_naming_the_holder(tmp_path):
    from foam_cases import openfoam

    if openfoam.find() is None:
        pytest.skip("OpenFOAM not installed: foam_cases run stops at exit 3 before the folder")
    run = tmp_path / "run"
    p = _holder(run)
    try:
        r = subprocess.run([sys.executable, "-m", "foam_cases", "run", "--case", "hydrostatic_cylinder_2d",
                            "--out", str(run), "--force"], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, r.stderr
        assert f"pid {p.pid}" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert (run / "forces.csv").read_text() == "held\n"
    finally:
        _stop(p)


def test_refused_without_force_leaves_folder_untouched(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "forces.csv").write_text("precious\n")
    with pytest.raises(rundir.RunFolderError, match="--force"):
        with rundir.new_run_folder(run, force=False):
            pass
    assert sorted(p.name for p in run.iterdir()) == ["forces.csv"]
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(rundir.RunFolderError, match="not a folder"):
        with rundir.new_run_folder(f, force=True):
            pass


def test_write_json_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "summary.json"
    rundir.write_json(path, {"status": "running"})
    assert json.loads(path.read_text()) == {"status": "running"}

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        rundir.write_json(path, {"status": "completed"})
    assert json.loads(path.read_text()) == {"status": "running"}  # the old file, whole
