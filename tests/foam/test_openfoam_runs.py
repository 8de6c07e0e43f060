"""Runs with OpenFOAM's binaries (marker ``openfoam``; skipped when interFoam is not found).

Coarse 2D mesh (10 mm, 1,716 cells), short end times: about a minute in all on 2 cores.
"""
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compare import theory as th
from compare.metrics import start_impulse
from foam_cases import config, openfoam, results, runner
from sloshcase.motion import sway_displacement

pytestmark = [
    pytest.mark.openfoam,
    pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found"),
]
ROOT = Path(__file__).resolve().parents[2]
GAUGES = [[0.0], [0.15], [-0.15]]  # wave gauges (tank coordinates, m): the centre and two mirror points


def _run(tmp_path_factory, name, overrides, **kw):
    out = tmp_path_factory.mktemp(name) / "run"
    cfg = config.from_dict(overrides)
    summary = runner.run(cfg, out, argv=["pytest", name], log=lambda *_: None, **kw)
    return cfg, out, summary


@pytest.fixture(scope="module")
def hydrostatic(tmp_path_factory):
    """Hydrostatic 2D coarse run, 1 s, with the smoke test on the same mesh."""
    return _run(tmp_path_factory, "hydro", {"case": "hydrostatic_cylinder_2d", "time": {"t_end": 1.0},
                                            "foam": {"vtk": False}, "output": {"gauges": GAUGES}})


@pytest.fixture(scope="module")
def sway(tmp_path_factory):
    """Impulsive 1.2 Hz sway, 2D coarse, 0.6 s (smoke test skipped: the hydrostatic fixture passes it on the
    identical mesh)."""
    return _run(tmp_path_factory, "sway", {"case": "cylinder_sway_2d", "time": {"t_end": 0.6, "output_interval": 0.2},
                                           "output": {"gauges": GAUGES}}, smoke=False)


def test_coarse_mesh_passes_checkmesh_and_smoke_test(hydrostatic):
    _, out, s = hydrostatic
    assert "Mesh OK." in (out / "case" / "log.checkMesh").read_text()
    smoke = s["smoke_test"]
    assert smoke["passed"] is True
    assert smoke["max_courant"] < 1e-6 and smoke["time_steps"] > 10


def test_gauges_read_the_still_level_at_rest(hydrostatic):
    """gauges.csv of the VOF run (column integral of alpha over the gauge's cells): the still level
    z = 0 (half full; the castellated mesh puts a cell face on it) within half a cell, every step."""
    cfg, out, s = hydrostatic
    path = out / "gauges.csv"
    assert path.read_text().splitlines()[0] == "t,z_0,z_1,z_2"
    g = np.loadtxt(path, delimiter=",", skiprows=1)
    assert g.shape[1] == 4 and len(g) == s["time_steps"] and g[-1, 0] == pytest.approx(1.0)
    assert np.all(np.abs(g[:, 1:]) <= 0.5 * cfg.cell_size), np.abs(g[:, 1:]).max()
    assert s["gauges"]["positions_m"] == [[0.0, 0.0], [0.15, 0.0], [-0.15, 0.0]]


def test_gauges_move_with_the_tank(sway):
    """Under sway the gauges are fixed to the tank: the first (antisymmetric) mode lifts one side as it
    lowers the other, so z(0.15) and z(-0.15) move in opposition and the centre stays near the level."""
    cfg, out, s = sway
    g = np.loadtxt(out / "gauges.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(g)) and g[-1, 0] == pytest.approx(0.6)
    right, left, centre = g[:, 2], g[:, 3], g[:, 1]
    swing = np.abs(right - left).max()
    # measured (10 mm mesh, 0.6 s): swing 52.9 mm, max |z(0.15) + z(-0.15)| 0.084 swing, max |z(0)| 0.071 swing
    assert swing > 4 * cfg.cell_size
    assert np.abs(right + left).max() < 0.2 * swing
    assert np.abs(centre).max() < 0.2 * swing


def test_hydrostatic_forces(hydrostatic):
    cfg, out, s = hydrostatic
    f = results.read_forces_csv(out / "forces.csv")
    W = cfg.liquid_weight  # exact liquid weight of the whole tank, 800 N
    assert f[-1, 0] == pytest.approx(1.0)
    # Fz = -(liquid weight) within 2 %; the castellated circle holds 1.1 % less water at 10 mm
    assert np.all(np.abs(f[:, 4] / -W - 1) < 0.02)
    # ... and the mesh's own water + air weight to 0.05 % (the force integrates exactly what is there)
    air = cfg.foam.rho_air * cfg.fluid.g * (s["liquid_weight_mesh_N"] / (cfg.fluid.rho * cfg.fluid.g))
    assert np.all(np.abs(f[:, 4] / -(s["liquid_weight_mesh_N"] + air) - 1) < 5e-4)
    assert np.max(np.abs(f[:, 2])) < 0.01 * W
    assert np.all(f[:, 1] == 0) and np.all(f[:, 3] == 0)
    assert s["force_scale"] == pytest.approx(cfg.tank.length / 0.01)


def test_sway_run_writes_valid_outputs(sway):
    cfg, out, s = sway
    assert s["status"] == "completed"
    for name in ("config.toml", "provenance.json", "forces.csv", "summary.json", "snapshots.pvd"):
        assert (out / name).is_file(), name
    assert config.load(out / "config.toml") == cfg
    prov = json.loads((out / "provenance.json").read_text())
    # the version read independently off the solver's own banner ("Build  : OPENFOAM=1912 patch=200626")
    build = re.search(r"^Build\s*:\s*OPENFOAM=(\d+) patch=(\d+)", (out / "case" / "log.interFoam").read_text(), re.M)
    assert build and prov["openfoam_version"] == f"v{build[1]} (patch {build[2]})", prov["openfoam_version"]
    assert {"git_revision", "packages", "command_line", "host"} <= set(prov)
    assert (out / "forces.csv").read_text().splitlines()[0] == "t,x_tank,Fx,Fy,Fz"
    f = results.read_forces_csv(out / "forces.csv")
    assert np.all(np.isfinite(f)) and np.all(np.diff(f[:, 0]) > 0)
    assert f[-1, 0] == pytest.approx(0.6)
    assert len(f) == s["time_steps"]
    A, w = cfg.motion.amplitude, 2 * math.pi * cfg.motion.frequency
    assert f[:, 1] == pytest.approx(A * np.sin(w * f[:, 0]), rel=1e-8, abs=1e-12)  # csv: 9 digits
    # the impulsive start: the first step's spike carries the frozen-surface impulse of linear theory,
    # measured +0.5 % over the first 0.05 cycle; then, over 0.2-0.6 s, max|Fx| follows linear theory:
    # 62.88 N against 62.73 N (+0.2 %) (both measured with this fixture's run)
    theo = th.cylinder_theory(cfg.tank.radius, cfg.tank.fill, n_modes=6)
    imp = _impulse_rel(theo.modes, f, A, cfg.motion.frequency, cfg.tank.length)
    assert abs(imp) < 0.02, imp
    later = f[f[:, 0] > 0.2]
    ft, _ = th.force_history(theo.modes, later[:, 0], A, cfg.motion.frequency, length=cfg.tank.length)
    peak = np.max(np.abs(later[:, 2])) / np.max(np.abs(ft)) - 1
    assert abs(peak) < 0.01, peak
    # vertical force: the mesh's liquid weight (the castellated circle holds 1.1 % less) to within the
    # second-order sloshing part, measured max 1.7 %
    assert np.all(np.abs(later[:, 4] / -s["liquid_weight_mesh_N"] - 1) < 0.04)
    # the mesh moved with the tank: points at the last write are displaced by x_tank(0.6)
    assert s["snapshots"]["count"] == 4
    assert s["cells"] * s["time_steps"] / s["wall_time_s"] == pytest.approx(s["cell_steps_per_second"])


def _points(path):
    text = Path(path).read_text()
    body = text[text.index("(", text.index("}")) + 1:]
    return np.array([list(map(float, m.split())) for m in
                     __import__("re").findall(r"\(([-0-9.eE+]+ [-0-9.eE+]+ [-0-9.eE+]+)\)", body)])


def test_mesh_follows_the_tank(sway):
    cfg, out, s = sway
    d = _points(out / "case" / "0.6" / "polyMesh" / "points") - _points(out / "case" / "constant" / "polyMesh" / "points")
    x = sway_displacement(0.6, cfg.motion.amplitude, cfg.motion.frequency, 0.0)
    assert d[:, 0] == pytest.approx(x, abs=5e-9)  # points written with writePrecision 8
    assert np.all(d[:, 1:] == 0)


def test_np2_path_and_ramped_start_match_serial(tmp_path_factory):
    """CLI with --np 2 (decomposePar, mpirun, reconstructPar) and a ramped start (tabulated6DoFMotion):
    the same run serial and on 2 processes gives the same forces."""
    base = tmp_path_factory.mktemp("np")
    runs = {}
    for n in (1, 2):
        out = base / f"np{n}"
        r = subprocess.run([sys.executable, "-m", "foam_cases", "run", "--case", "cylinder_sway_2d", "--freq", "1.2",
                            "--res", "coarse", "--t-end", "0.4", "--ramp-time", "0.3", "--np", str(n),
                            "--out", str(out), "--skip-smoke-test", "--no-vtk"],
                           capture_output=True, text=True, cwd=ROOT, timeout=240)
        assert r.returncode == 0, r.stderr
        runs[n] = results.read_forces_csv(out / "forces.csv")
    assert (base / "np2" / "case" / "processor1").is_dir()
    assert (base / "np2" / "case" / "0.4" / "alpha.water").is_file()  # reconstructed
    a, b = runs[1], runs[2]
    # ramped start: no spike; x_tank follows the shared ramp formula
    assert np.max(np.abs(a[:, 2])) < 100
    ref = [sway_displacement(t, 0.015, 1.2, 0.3) for t in a[:, 0]]
    assert a[:, 1] == pytest.approx(ref, rel=1e-8, abs=1e-12)
    # serial and parallel agree to the linear solvers' tolerance (interpolated onto the serial times)
    fb = np.interp(a[:, 0], b[:, 0], b[:, 2])
    assert np.max(np.abs(fb - a[:, 2])) < 0.02 * np.max(np.abs(a[:, 2])) + 0.5


def _impulse_rel(modes, f, A, freq, length):
    """Start impulse over the first 0.05 cycle (compare.metrics.start_impulse) against linear theory's:
    the frozen-surface impulse -(m_L - sum m_n) A w L plus the integral of its force over the span."""
    span = 0.05 / freq
    ts = np.linspace(0.0, span, 2001)
    ft, jump = th.force_history(modes, ts, A, freq, length=length)
    return start_impulse(f[:, 0], f[:, 2], span) / (jump + np.trapezoid(ft, ts)) - 1


def test_small_amplitude_sway_follows_linear_theory(tmp_path):
    """Physics regression: 2D coarse (10 mm), 1.0 Hz, A = 1.5 mm (A / R = 0.6 %), impulsive start, 1 s.
    Against undamped linear theory (compare.theory, 6 modes) the VOF force follows the start impulse
    to -0.06 % and Fx over 0.05-1 s to 1.9 % (l2) / 2.9 % (max|dF| / max|F|), measured with this run.
    Later the 0.6 % lower VOF sloshing frequency and its damping (BENCHMARKS.md, free decay) make the
    beat of forced and free parts drift apart (l2 7 % over 1.5-2 s), so the window stops at 1 s."""
    out = tmp_path / "run"
    cfg = config.from_dict({"case": "cylinder_sway_2d", "motion": {"frequency": 1.0, "amplitude": 0.0015},
                            "time": {"t_end": 1.0}, "foam": {"vtk": False}})
    runner.run(cfg, out, argv=["pytest", "small"], log=lambda *_: None, smoke=False)
    f = results.read_forces_csv(out / "forces.csv")
    theo = th.cylinder_theory(cfg.tank.radius, cfg.tank.fill, n_modes=6)
    imp = _impulse_rel(theo.modes, f, 0.0015, 1.0, cfg.tank.length)
    assert abs(imp) < 0.003, imp
    m = f[:, 0] > 0.05
    ft, _ = th.force_history(theo.modes, f[m, 0], 0.0015, 1.0, length=cfg.tank.length)
    l2 = np.linalg.norm(f[m, 2] - ft) / np.linalg.norm(ft)
    worst = np.max(np.abs(f[m, 2] - ft)) / np.max(np.abs(ft))
    assert l2 < 0.04 and worst < 0.06, (l2, worst)


def test_smoke_test_guards_the_production_run(tmp_path):
    """A smoke test that fails (here made to fail: foam.smoke_max_co = 1e-20 against the castellated
    mesh's 3e-14) refuses the production run with a clear message, and no interFoam run is started."""
    out = tmp_path / "guard"
    toml = tmp_path / "strict.toml"
    toml.write_text('case = "cylinder_sway_2d"\n[foam]\nsmoke_max_co = 1e-20\n')
    r = subprocess.run([sys.executable, "-m", "foam_cases", "run", "--config", str(toml), "--t-end", "0.05",
                        "--out", str(out), "--no-vtk"], capture_output=True, text=True, cwd=ROOT, timeout=240)
    s = json.loads((out / "summary.json").read_text())
    assert r.returncode == 1, r.stderr[-2000:]
    assert "smoke test failed" in r.stderr and "refusing the production run" in r.stderr
    assert s["status"] == "failed" and s["smoke_test"]["passed"] is False
    assert 0 < s["smoke_test"]["max_courant"] and s["smoke_test"]["limit"] == 1e-20
    assert not (out / "case" / "log.interFoam").exists()


def test_ogrid_smoke_test_fails_on_v1912(tmp_path):
    """The body-fitted O-grid does not keep the liquid at rest with Debian's v1912 (measured: max
    Courant 6e6, then a floating-point exception in GAMG), so its run is refused."""
    inst = openfoam.find()
    version = (subprocess.run(["dpkg-query", "-W", "-f", "${Version}", "openfoam"], capture_output=True,
                              text=True).stdout if shutil.which("dpkg-query") else "")
    if not version.startswith("1912") or not inst.interfoam.startswith("/usr/bin"):
        pytest.skip(f"the O-grid result is measured with Debian's openfoam 1912 only (found {inst.interfoam})")
    out = tmp_path / "og"
    r = subprocess.run([sys.executable, "-m", "foam_cases", "run", "--case", "cylinder_sway_2d", "--mesh", "ogrid",
                        "--t-end", "0.05", "--out", str(out), "--no-vtk"],
                       capture_output=True, text=True, cwd=ROOT, timeout=240)
    s = json.loads((out / "summary.json").read_text())
    assert r.returncode == 1 and "smoke test failed" in r.stderr, r.stderr[-2000:]
    assert s["smoke_test"]["passed"] is False and s["smoke_test"]["max_courant"] > 1.0, s["smoke_test"]
    assert not (out / "case" / "log.interFoam").exists()


def test_heave_table_run_feels_the_vertical_acceleration(tmp_path):
    """[motion] kind = "table" with a z column, OpenFOAM (the MPS check of the same heave: tests/mps/test_rigid_motion.py): z = c (1 - cos W t),
    c = 5 mm, W = 2 pi 2 rad/s, no sway.  A liquid heaved with its tank feels Fz = -W_mesh (1 + z''/g):
    measured within 0.64 % of the weight after the start transient (t > 0.05 s; the jump of z'' from 0
    to c W^2 at t = 0 gives a first-step spike).  The run folder keeps the table."""
    c, W = 0.005, 2 * math.pi * 2.0
    t = np.linspace(0.0, 0.5, 101)
    table = tmp_path / "heave.csv"
    table.write_text("t,x,z\n" + "".join(f"{float(a)!r},0.0,{c * (1 - math.cos(W * a))!r}\n" for a in t))
    cfg = config.from_dict({"case": "cylinder_sway_2d", "motion": {"kind": "table", "table": str(table)},
                            "time": {"t_end": 0.5, "output_interval": 0.5}, "foam": {"vtk": False}})
    out = tmp_path / "run"
    s = runner.run(cfg, out, argv=["pytest"], log=lambda *_: None, smoke=False)
    assert s["status"] == "completed" and s["motion"] == "tabulated6DoFMotion"
    f = results.read_forces_csv(out / "forces.csv")
    assert f[-1, 0] == pytest.approx(0.5) and np.all(f[:, 1] == 0)
    weight = s["liquid_weight_mesh_N"] * (1 + cfg.foam.rho_air / cfg.fluid.rho)  # water + air of the mesh
    expect = -weight * (1 + c * W * W * np.cos(W * f[:, 0]) / cfg.fluid.g)
    later = f[:, 0] > 0.05
    assert np.abs(f[later, 4] - expect[later]).max() < 0.015 * weight
    assert np.abs(f[:, 2]).max() < 1e-4 * weight
    assert (out / "motion_table.csv").read_bytes() == table.read_bytes()
    assert json.loads((out / "provenance.json").read_text())["motion_table"]["copy"] == "motion_table.csv"
