"""OpenFOAM side of issue 6 (item 4): interruption, resume from the latest complete time folder, and
a solver failure reported with its log.  The first tests need no OpenFOAM; the runs (marker
``openfoam``) use the coarse 2D mesh (1,716 cells) and take some 20 s in all."""
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from foam_cases import openfoam, results, runner

ROOT = Path(__file__).resolve().parents[2]
FOOTER = runner.FOOTER + "\n"


def _field(path: Path, complete=True):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("FoamFile { }\ninternalField uniform 0;\n" + (FOOTER if complete else "(0.1 0.2\n"))


def _time_dir(root: Path, name: str, complete=True, drop=None):
    for f in runner.REQUIRED_FIELDS:
        if f != drop:
            _field(root / name / f, complete or f != "p_rgh")
    if name != "0":
        _field(root / name / "uniform" / "time")


def test_resume_legs_go_back_to_the_write_grid():
    assert runner.resume_legs(0.5, 2.0, 0.05) == [(2.0, 0.05)]  # on the grid: one leg
    legs = runner.resume_legs(0.834, 2.0, 0.05)
    assert len(legs) == 2 and legs[0][0] == pytest.approx(0.85) and legs[0][1] == pytest.approx(0.016)
    assert legs[1] == (2.0, 0.05)
    assert runner.resume_legs(1.99, 2.0, 0.05) == [(2.0, pytest.approx(0.01))]  # the grid time is the end


def test_latest_complete_time_skips_and_keeps_cut_folders(tmp_path):
    case = tmp_path / "case"
    _time_dir(case, "0")
    _time_dir(case, "0.05")
    _time_dir(case, "0.1", complete=False)  # p_rgh cut short (no footer)
    _time_dir(case, "0.15", drop="U")  # U never written
    (case / "constant").mkdir()
    t, moved = runner.latest_complete_time(case, 1)
    assert t == 0.05
    assert moved == ["incomplete-0.1", "incomplete-0.15"]
    assert (case / "incomplete-0.1" / "p_rgh").is_file() and not (case / "0.1").exists()
    assert [p.name for _, p in runner.time_dirs(case)] == ["0", "0.05"]


def test_latest_complete_time_needs_every_processor(tmp_path):
    case = tmp_path / "case"
    for i in range(2):
        for name in ("0", "0.05", "0.1"):
            _time_dir(case / f"processor{i}", name, complete=not (i == 1 and name == "0.1"))
    t, moved = runner.latest_complete_time(case, 2)
    assert t == 0.05 and moved == ["processor0/incomplete-0.1", "processor1/incomplete-0.1"]
    with pytest.raises(runner.RunFolderError, match="processor2"):
        runner.latest_complete_time(case, 3)


def test_force_files_in_the_order_written(tmp_path):
    """A second resume from the same time writes force_<time>.dat next to force.dat."""
    root = tmp_path / "postProcessing" / "forces"
    for d, name in (("0", "force.dat"), ("0.5", "force.dat"), ("0.5", "force_0.5.dat")):
        (root / d).mkdir(parents=True, exist_ok=True)
        (root / d / name).write_text("")
        time.sleep(0.01)
    assert [f"{p.parent.name}/{p.name}" for p in results.force_files(tmp_path)] == [
        "0/force.dat", "0.5/force.dat", "0.5/force_0.5.dat"]


# --------------------------------------------------------------------------- with OpenFOAM
RUN = ["--case", "cylinder_sway_2d", "--res", "coarse", "--t-end", "1.0", "--skip-smoke-test", "--no-vtk"]


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "foam_cases", "run", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight") / "run"
    p = _cli(*RUN, "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """The same run, sent SIGTERM once the 0.3 s fields are written."""
    out = tmp_path_factory.mktemp("interrupted") / "run"
    proc = subprocess.Popen([sys.executable, "-m", "foam_cases", "run", *RUN, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    t0 = time.time()
    while not (out / "case" / "0.3" / "uniform" / "time").is_file():
        assert proc.poll() is None and time.time() - t0 < 120, "the run ended before it could be interrupted"
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    return out, proc.returncode, err


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM not found")
def test_sigterm_writes_the_fields_and_marks_the_run(interrupted):
    out, rc, err = interrupted
    assert rc == 130, err
    assert "interrupted (SIGTERM)" in err and f"--resume {out}" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and "--resume" in s["error"]
    t_stop = s["simulated_time_s"]
    assert 0.3 <= t_stop < 1.0
    assert runner.time_dir_complete(out / "case" / f"{t_stop:.8g}", t_stop)  # written on the signal
    text = (out / "forces.csv").read_text()
    assert text.endswith("\n")
    rows = results.read_forces_csv(out / "forces.csv")
    assert rows[-1, 0] == pytest.approx(t_stop) and np.isfinite(rows).all()


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM not found")
def test_resume_matches_the_straight_run(straight, interrupted, tmp_path):
    src, _, _ = interrupted
    out = tmp_path / "run"
    shutil.copytree(src, out)
    t_stop = json.loads((out / "summary.json").read_text())["simulated_time_s"]
    p = _cli("--resume", str(out))
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["resumes"][0]["from_time_s"] == pytest.approx(t_stop)
    # later write times are back on the 0.05 s grid
    later = [t for t, _ in runner.time_dirs(out / "case") if t > t_stop + 1e-9]
    assert later and all(abs(t / 0.05 - round(t / 0.05)) < 1e-6 for t in later) and later[-1] == pytest.approx(1.0)
    a = results.read_forces_csv(straight / "forces.csv")
    b = results.read_forces_csv(out / "forces.csv")
    before = a[:, 0] <= t_stop + 1e-9
    assert np.array_equal(a[before], b[b[:, 0] <= t_stop + 1e-9])  # the rows up to the restart are kept as written
    after = b[:, 0] > t_stop + 1e-9
    fa = np.interp(b[after, 0], a[:, 0], a[:, 2])
    # not bit-identical: the restart changes the adaptive time-step sequence (BENCHMARKS.md)
    assert np.max(np.abs(fa - b[after, 2])) < 0.02 * np.max(np.abs(a[a[:, 0] > 0.1, 2])) + 0.5
    assert b[-1, 0] == pytest.approx(1.0)


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM not found")
def test_solver_failure_keeps_the_forces_and_shows_the_log(interrupted, tmp_path):
    """A field OpenFOAM cannot read (the keyword spoiled, the footer intact): interFoam stops with
    FOAM FATAL IO ERROR; the CLI shows the log's tail, summary.json says failed and forces.csv keeps
    the rows of the interrupted run."""
    src, _, _ = interrupted
    out = tmp_path / "run"
    shutil.copytree(src, out)
    t_stop = json.loads((out / "summary.json").read_text())["simulated_time_s"]
    f = out / "case" / f"{t_stop:.8g}" / "p_rgh"
    f.write_text(f.read_text().replace("internalField", "internalFeld", 1))
    p = _cli("--resume", str(out))
    assert p.returncode == 1
    assert "run failed" in p.stderr and "FOAM FATAL" in p.stderr, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "interFoam" in s["error"]
    rows = results.read_forces_csv(out / "forces.csv")
    assert rows[-1, 0] == pytest.approx(t_stop) and len(rows) == s["forces_rows"]
