"""Blow-up detection (issue 6, item 3): the run stops with a message naming the step, the time and
the cause; what was written is kept and summary.json records the failure."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from mps.run import RunError, Simulation, prepare_run_dir, resolve_config

ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _cfg():
    return resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "time": {"t_end": 0.1, "output_interval": 0.0}}])


def _rows(path):
    text = path.read_text()
    assert text.endswith("\n")
    return text.splitlines()


def test_nan_velocity_injected_mid_run_is_detected(tmp_path, monkeypatch):
    """A NaN put into one fluid particle's velocity after the 5th step's move (through the backend
    API, as a bug in a stage would) makes the positions non-finite in step 6; the neighbour-list
    check stops the run there, before any non-finite number reaches forces.csv."""
    sim = Simulation(_cfg())
    real = sim.backend.move_fluid

    def move_fluid(st):
        real(st)
        if sim.step_no == 4:  # inside step 5
            st.vel[np.flatnonzero(st.fluid)[0]] = np.nan

    monkeypatch.setattr(sim.backend, "move_fluid", move_fluid)
    out = prepare_run_dir(tmp_path / "run", False)
    with pytest.raises(RunError) as e:
        sim.run(out, progress=False)
    msg = str(e.value)
    assert "non-finite" in msg and "step 6" in msg and "t = 0.0075 s" in msg, msg
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["message"] == msg and s["steps"] == 5
    rows = _rows(out / "forces.csv")
    assert len(rows) == 1 + 5  # the five completed steps are kept
    assert np.all(np.isfinite(np.loadtxt(out / "forces.csv", delimiter=",", skiprows=1)))


def test_particles_far_outside_the_tank_are_detected(tmp_path, monkeypatch):
    sim = Simulation(_cfg())
    real = sim.backend.move_fluid

    def move_fluid(st):
        real(st)
        if sim.step_no == 2:
            st.pos[np.flatnonzero(st.fluid)[0], 0] += 100.0  # 100 m away

    monkeypatch.setattr(sim.backend, "move_fluid", move_fluid)
    out = prepare_run_dir(tmp_path / "run", False)
    with pytest.raises(RunError, match=r"left the tank .* at step 3, t = 0.003 s"):
        sim.run(out, progress=False)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "left the tank" in s["message"]
    assert len(_rows(out / "forces.csv")) == 1 + 2


def test_ppe_not_converging_stops_the_run(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "mps", "run", "cylinder_sway_2d", "--dx", "0.03", "--t-end", "0.3",
                        "--set", "mps.ppe_maxiter=2", "--set", "time.output_interval=0", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, env=ENV, timeout=120)
    assert p.returncode == 1
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "PPE not converged" in lines[0] and "consecutive steps, at step 10" in lines[0], p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["steps"] == 10
    assert len(_rows(out / "forces.csv")) == 1 + 9


def test_kinetic_energy_jump_is_detected(tmp_path, monkeypatch):
    """A uniform 3 m/s kick given to the liquid inside step 20 (after the pressure correction, as a
    bug in a stage would) adds 0.5 M (3 m/s)^2 = 360 J, far above what gravity and the wall can
    supply in 10 steps (mps.run.power_bound), while no particle exceeds the speed limit (10 u_ref):
    the kinetic-energy check stops the run at step 20 and names it."""
    sim = Simulation(_cfg())
    real = sim.backend.correct

    def correct(st):
        real(st)
        if sim.step_no == 19:  # inside step 20
            st.vel[np.flatnonzero(st.fluid), 0] += 3.0

    monkeypatch.setattr(sim.backend, "correct", correct)
    out = prepare_run_dir(tmp_path / "run", False)
    with pytest.raises(RunError) as e:
        sim.run(out, progress=False)
    msg = str(e.value)
    assert "kinetic energy jumped" in msg and "at step 20, t = 0.03 s" in msg, msg
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["message"] == msg and s["steps"] == 20


def test_kinetic_energy_check_can_be_turned_off(tmp_path, monkeypatch):
    """The same kick with mps.energy_jump = 0 is not caught at step 20 (the speed check alone)."""
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03, "energy_jump": 0.0},
                                               "time": {"t_end": 0.0315, "output_interval": 0.0}}])
    sim = Simulation(cfg)
    real = sim.backend.correct

    def correct(st):
        real(st)
        if sim.step_no == 19:
            st.vel[np.flatnonzero(st.fluid), 0] += 3.0

    monkeypatch.setattr(sim.backend, "correct", correct)
    res = sim.run(prepare_run_dir(tmp_path / "run", False), progress=False)
    assert res.summary["status"] == "completed" and res.summary["steps"] == 21


def test_power_bound_exceeds_the_measured_kinetic_energy_rise(tmp_path):
    """The bound of the check against a real run, not against its own formula: 2D, l0 = 0.03 m,
    1.2 Hz (resonant, the most violent case), impulsive start, 1.5 s.  The rise of kinetic energy
    over each CHECK_EVERY steps (the check's own windows, diagnostics.csv) peaks at 20.3 W against
    P_ref = 1957 W (1.0 %; measured with this test's command `mps run cylinder_sway_2d --dx 0.03
    --freq 1.2 --t-end 1.5`); power_bound's docstring promises under 5 % on real sloshing."""
    from mps.run import CHECK_EVERY, power_bound, run_case

    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "motion": {"frequency": 1.2},
                                               "time": {"t_end": 1.5, "output_interval": 0.0}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    assert res.summary["status"] == "completed"
    d = np.loadtxt(res.run_dir / "diagnostics.csv", delimiter=",", skiprows=1)
    k = d[CHECK_EVERY - 1::CHECK_EVERY]
    rate = np.diff(k[:, 4]) / np.diff(k[:, 0])
    p = power_bound(cfg, res.summary["liquid_mass_kg"])
    assert p == pytest.approx(1957.4, rel=1e-3)  # M = 81.2 kg of particles, 1.2 Hz, A = 15 mm
    assert 0.002 * p < rate.max() < 0.05 * p, (rate.max(), p)
