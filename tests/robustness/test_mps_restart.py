"""Checkpoint, SIGTERM and resume of the MPS solver (issue 6, items 1, 2 and 5).

A coarse 2D run (dx = 0.03 m, 264 particles, 2000 steps of 1.5 ms) is run straight through (A) and,
separately, stopped by SIGTERM sent to the subprocess after its first checkpoint and resumed (B).
On the CPU B must reproduce A byte for byte.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mps import checkpoint as ckpt
from mps.run import Simulation, resolve_config

ARGS = ["cylinder_sway_2d", "--dx", "0.03", "--t-end", "3.0", "--set", "time.output_interval=0",
        "--set", "output.checkpoint_interval=0.3", "--set", "output.probes=[[0.15, 0.0, 0.0]]"]
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}
FILES = ("forces.csv", "diagnostics.csv", "probes.csv")


def mps(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "mps", *args], capture_output=True, text=True, env=ENV, timeout=timeout)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """Run A: uninterrupted."""
    out = tmp_path_factory.mktemp("straight") / "A"
    p = mps("run", *ARGS, "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    return out


def _interrupt(out: Path, args=ARGS) -> subprocess.CompletedProcess:
    """Start run B, send SIGTERM once its first checkpoint is on disk, return the finished process."""
    proc = subprocess.Popen([sys.executable, "-m", "mps", "run", *args, "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    t0 = time.monotonic()
    while not ckpt.list_checkpoints(out):
        assert proc.poll() is None, "run ended before its first checkpoint"
        assert time.monotonic() - t0 < 60
        time.sleep(0.005)
    proc.send_signal(signal.SIGTERM)
    so, se = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(proc.args, proc.returncode, so, se)


def _rows(path: Path) -> list[str]:
    text = path.read_text()
    assert text.endswith("\n"), f"{path.name} ends in a partial line"
    return text.splitlines()


def test_sigterm_then_resume_reproduces_the_uninterrupted_run(straight, tmp_path):
    out = tmp_path / "B"
    p = _interrupt(out)
    assert p.returncode == 130, p.stderr
    assert "SIGTERM" in p.stderr and "--resume" in p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and 0 < s["steps"] < 2000
    # a checkpoint was written at the interruption, and forces.csv holds exactly the rows up to it
    newest = ckpt.list_checkpoints(out)[-1]
    assert newest.name == f"ckpt_{s['steps']:09d}.npz"
    rows = _rows(out / "forces.csv")
    assert len(rows) == 1 + s["steps"] and all(len(r.split(",")) == 5 for r in rows)
    a_rows = _rows(straight / "forces.csv")
    assert rows == a_rows[:len(rows)]

    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    for name in FILES:
        assert (out / name).read_bytes() == (straight / name).read_bytes(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["steps"] == 2000
    assert s["resumed_from"]["checkpoint"] == newest.name
    assert len(json.loads((out / "provenance.json").read_text())["resumes"]) == 1
    assert len(ckpt.list_checkpoints(out)) == ckpt.KEEP


def test_corrupt_newest_checkpoint_falls_back_to_the_previous_one(straight, tmp_path):
    """Resume a copy of A from its second-newest checkpoint after the newest is cut in half: one
    warning line naming the bad file, and the rows after the fallback point are reproduced exactly."""
    out = tmp_path / "C"
    shutil.copytree(straight, out)
    files = ckpt.list_checkpoints(out)
    assert len(files) == ckpt.KEEP
    bad = files[-1]
    bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])
    with open(out / "forces.csv", "a") as fh:  # a partial line, as if the writer had been killed
        fh.write("3.0015,0.01,12")
    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    warn = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warn) == 1 and bad.name in warn[0] and "previous" in warn[0], r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["resumed_from"]["checkpoint"] == files[-2].name
    for name in FILES:
        assert (out / name).read_bytes() == (straight / name).read_bytes(), name


def test_no_valid_checkpoint_is_a_one_line_error(straight, tmp_path):
    out = tmp_path / "D"
    shutil.copytree(straight, out)
    for f in ckpt.list_checkpoints(out):
        f.write_text("not a checkpoint")
    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 1
    err = [ln for ln in r.stderr.splitlines() if "error" in ln]
    assert len(err) == 1 and "no valid checkpoint" in err[0], r.stderr
    assert (out / "forces.csv").read_bytes() == (straight / "forces.csv").read_bytes()  # nothing lost


def test_incompatible_checkpoints_are_refused(straight, tmp_path):
    cfg = resolve_config(str(straight / "config.toml"))
    sim = Simulation(cfg)
    good = ckpt.list_checkpoints(straight)[-1]
    n = sim.counts["total"]
    assert ckpt.load(good, sim.config_hash(), n, "float64").step == 2000
    with pytest.raises(ckpt.CheckpointError, match="another configuration"):
        ckpt.load(good, "0" * 64, n, "float64")
    with pytest.raises(ckpt.CheckpointError, match="particles"):
        ckpt.load(good, sim.config_hash(), n + 1, "float64")
    with pytest.raises(ckpt.CheckpointError, match="dtype"):
        ckpt.load(good, sim.config_hash(), n, "float32")
    # an archive holding an object array (pickle) is not unpickled
    with np.load(good) as z:
        data = {k: z[k] for k in z.files}
    data["p"] = np.array([{"x": 1}], dtype=object)
    evil = tmp_path / "ckpt_000000001.npz"
    np.savez(evil, **data)
    with pytest.raises(ckpt.CheckpointError, match="unreadable"):
        ckpt.load(evil, sim.config_hash(), n, "float64")
    # another format version
    hdr = json.loads(str(data["header"]))
    hdr["format_version"] = 99
    data["header"] = np.array(json.dumps(hdr))
    data["p"] = np.zeros(n)
    np.savez(evil, **data)
    with pytest.raises(ckpt.CheckpointError, match="format version 99"):
        ckpt.load(evil, sim.config_hash(), n, "float64")


def test_resume_after_an_update_that_added_a_configuration_key(straight, tmp_path):
    """A run interrupted under an older version (its config.toml and checkpoints without a key that the
    update added at its default, here output.front) resumes under the new one and matches run A; an
    edit of a value in config.toml is still refused."""
    from mps import config as C

    out = tmp_path / "B"
    assert _interrupt(out).returncode == 130
    old = C.read_toml(str(out / "config.toml"))
    del old["output"]["front"]  # what the older version wrote
    (out / "config.toml").write_text(C.to_toml(old))
    for path in ckpt.list_checkpoints(out):  # and the hash its checkpoints carry
        with np.load(path) as z:
            data = {k: z[k] for k in z.files}
        hdr = json.loads(str(data["header"]))
        hdr["config_hash"] = ckpt.config_hash(C.to_toml(old))
        data["header"] = np.array(json.dumps(hdr))
        np.savez(path, **data)
    edited = tmp_path / "C"
    shutil.copytree(out, edited)
    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    for name in FILES:
        assert (out / name).read_bytes() == (straight / name).read_bytes(), name
    text = (edited / "config.toml").read_text()
    assert "gamma = 0.01" in text
    (edited / "config.toml").write_text(text.replace("gamma = 0.01", "gamma = 0.02"))
    r = mps("run", "--resume", str(edited), "--quiet")
    assert r.returncode != 0 and "another configuration" in r.stderr, r.stderr


def test_two_identical_cpu_runs_give_identical_files(straight, tmp_path):
    out = tmp_path / "E"
    p = mps("run", *ARGS, "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    for name in FILES:
        assert (out / name).read_bytes() == (straight / name).read_bytes(), name
    for a, b in zip(ckpt.list_checkpoints(out), ckpt.list_checkpoints(straight)):
        with np.load(a) as za, np.load(b) as zb:
            for k in ("pos", "vel", "p", "pos_at_list"):
                assert np.array_equal(za[k], zb[k]), (a.name, k)


# -- the adaptive time step (issue 12): dt is a function of the state at each step, so a resumed run
# takes the same steps; 1.2 Hz at dx = 0.03 m sets dt from the Courant limit for part of the run (courant_max
# 0.1: the limit binds above 0.5 m/s; with the default 0.2 it bound only while a splash particle exceeded 1 m/s,
# which a round-off change of the PPE solve (SSOR for Jacobi, session 8) removed: largest speed 1.46 -> 0.91 m/s)
ADAPTIVE = [*ARGS, "--set", 'mps.dt_mode="adaptive"', "--set", "mps.dt_max=0.006",  # 4 x the fixed 1.5 ms
            "--set", "mps.courant_max=0.1"]


@pytest.fixture(scope="module")
def straight_adaptive(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight_adaptive") / "A"
    p = mps("run", *ADAPTIVE, "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    return out


def test_adaptive_dt_sigterm_then_resume_reproduces_the_uninterrupted_run(straight_adaptive, tmp_path):
    a = json.loads((straight_adaptive / "summary.json").read_text())
    dts = np.loadtxt(straight_adaptive / "diagnostics.csv", delimiter=",", skiprows=1, usecols=-1)
    assert len(dts) == a["steps"] and len(set(np.round(dts, 12))) > 2  # dt did change during the run
    assert abs(a["t_reached_s"] - 3.0) < 1e-12
    out = tmp_path / "B"
    p = _interrupt(out, ADAPTIVE)
    assert p.returncode == 130, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and 0 < s["steps"] < a["steps"]
    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    for name in FILES:
        assert (out / name).read_bytes() == (straight_adaptive / name).read_bytes(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["steps"] == a["steps"] and s["t_reached_s"] == a["t_reached_s"]
    newest = ckpt.list_checkpoints(out)[-1]
    with np.load(newest) as zb, np.load(ckpt.list_checkpoints(straight_adaptive)[-1]) as za:
        for k in ("pos", "vel", "p", "pos_at_list"):
            assert np.array_equal(za[k], zb[k]), k


# -- mps.ppe_solver = "amg" (issue 12): the checkpoint holds the matrix of the last AMG set-up and its
# age, so the resumed run rebuilds the same hierarchy and rebuilds it again at the same solve
AMG = [*ARGS, "--set", 'mps.ppe_solver="amg"', "--set", "mps.amg_reuse=7"]


def test_amg_sigterm_then_resume_reproduces_the_uninterrupted_run(tmp_path):
    a_dir = tmp_path / "A"
    p = mps("run", *AMG, "--out", str(a_dir), "--quiet")
    assert p.returncode == 0, p.stderr
    with np.load(ckpt.list_checkpoints(a_dir)[-1]) as z:
        assert "solver_amg_vals" in z.files and json.loads(str(z["header"]))["solver"]["amg_age"] >= 1
    _interrupt_resume_matches(tmp_path / "B", AMG, a_dir)


def _interrupt_resume_matches(out, args, straight):
    """Run ``args`` into ``out``, stop it with SIGTERM, resume it: the files equal the straight run's."""
    p = _interrupt(out, args)
    assert p.returncode == 130, p.stderr
    r = mps("run", "--resume", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    for name in FILES:
        assert (out / name).read_bytes() == (straight / name).read_bytes(), name


# -- mps.ppe_solver = "pcg_ssor" (issue 12) and "pcg_sym" (session 9): no solver state; the warm start is the
# checkpoint's pressure, the SSOR sweeps' order a function of the list's positions
@pytest.mark.parametrize("solver", ["pcg_ssor", "pcg_sym"])
def test_stateless_solver_sigterm_then_resume_reproduces_the_uninterrupted_run(tmp_path, solver):
    args = [*ARGS, "--set", f'mps.ppe_solver="{solver}"']
    a_dir = tmp_path / "A"
    p = mps("run", *args, "--out", str(a_dir), "--quiet")
    assert p.returncode == 0, p.stderr
    _interrupt_resume_matches(tmp_path / "B", args, a_dir)
