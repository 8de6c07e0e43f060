"""Pitch in the OpenFOAM cases: the motion table's pitch column and motion.pivot in
tabulated6DoFMotion (constant/motion.dat, CofG), checked against sloshcase's definition.

sloshcase.motion ("Pitch"): a tank point r (tank coordinates) is at p + d(t) + R(theta) (r - p),
d = (x - x(0), z - z(0)), R(theta) = [[cos, sin], [-sin, cos]] on (x, z) (a positive pitch lowers the
+x end), p = motion.pivot.  The mesh-motion test runs moveDynamicMesh only (no flow solve) on a coarse
2D box and compares every mesh point at the written times with that formula.
"""
import math
import re

import numpy as np
import pytest

from foam_cases import case, config, mesh, openfoam

PIVOT = [0.1, -0.3]  # off the box centre (and on the floor of the 1 m x 0.6 m box): a wrong CofG shows


def _pitch_table(path, t_end, deg=5.0, omega=2.0, sway=0.03):
    """t, x, pitch: pitch = deg sin(omega t) [degrees], x = sway (1 - cos(omega t)) [m]."""
    tt = np.round(np.arange(0.0, t_end + 0.05 + 1e-9, 0.005), 6)
    x = sway * (1.0 - np.cos(omega * tt))
    th = deg * np.sin(omega * tt)
    path.write_text("t,x,pitch\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in zip(tt.tolist(), x.tolist(), th.tolist())))
    return path


def _cfg(tmp_path, t_end=1.0, **extra):
    table = _pitch_table(tmp_path / "pitch.csv", t_end)
    d = {"case": "box_sway_2d", "motion": {"kind": "table", "table": str(table), "amplitude": 0.0, "pivot": PIVOT},
         "time": {"t_end": t_end, "output_interval": 0.25}, "foam": {"cell_size": 0.05, "vtk": False}}
    return config.from_dict(config.merge(d, extra))


def test_pitch_goes_into_the_table_and_cofg(tmp_path):
    from sloshcase import motion as sm
    cfg = _cfg(tmp_path)
    m = mesh.for_tank("castellated", cfg.tank, cfg.cell_size, 2)
    p = case.parameters(cfg, m, static=False, t_end=1.0, write_interval=0.25)
    assert p["motionFunction"] == "tabulated6DoFMotion" and p["centreOfRotation"] == (0.1, 0.0, -0.3)
    case.assemble(cfg, m, tmp_path / "case", p)
    text = (tmp_path / "case" / "constant" / "motion.dat").read_text()
    rows = re.findall(r"^\(([-0-9.e+]+) \(\(([-0-9.e+]+) 0 0\) \(0 ([-0-9.e+]+) 0\)\)\)$", text, flags=re.M)
    assert len(rows) == int(text.split("\n", 1)[0])
    t, x, th = (np.array([float(r[k]) for r in rows]) for k in range(3))
    mo = sm.from_config(cfg.motion)
    assert np.max(np.abs(th - case.PITCH_SIGN * 5.0 * np.sin(2.0 * t))) < 1e-6  # degrees, through the spline
    assert np.max(np.abs(th - case.PITCH_SIGN * np.degrees([mo.pitch(ti)[0] for ti in t]))) < 1e-9
    assert np.max(np.abs(x - 0.03 * (1 - np.cos(2.0 * t)))) < 1e-8
    dmd = (tmp_path / "case" / "constant" / "dynamicMeshDict").read_text()
    assert "CofG            $centreOfRotation;" in dmd
    assert re.search(r"^centreOfRotation\s+\(0\.1 0\.0 -0\.3\);", (tmp_path / "case" / "system" / "caseParameters")
                     .read_text(), flags=re.M)


def test_no_pitch_column_writes_zero_angles():
    cfg = config.from_dict({"case": "box_sway_2d", "motion": {"ramp_time": 0.1}, "time": {"t_end": 0.2}})
    text = case.motion_table(cfg, 0.2)
    assert text.count("(0 0 0)))") == int(text.split("\n", 1)[0])


def _points(path):
    """An ASCII polyMesh/points file -> (n, 3) array."""
    text = path.read_text()
    body = text[text.index("(", text.index("FoamFile") + 200 if "FoamFile" in text else 0):]
    n = int(re.search(r"\n(\d+)\s*\n\(", text).group(1))
    nums = re.findall(r"\(([-0-9.eE+]+) ([-0-9.eE+]+) ([-0-9.eE+]+)\)", body)
    pts = np.array(nums, float)
    assert len(pts) == n, (len(pts), n)
    return pts


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_moved_mesh_matches_sloshcase_pitch(tmp_path):
    """moveDynamicMesh (mesh motion only) on the 2D box at 50 mm (240 cells), pitch 5 deg sin(2 t) about
    (0.1, -0.3) with x = 0.03 (1 - cos 2t): every point at t = 0.25, 0.5, 0.75, 1 s is at
    p + d + R(theta) (r - p) of sloshcase to 1e-6 m (measured: ~1e-9 m, the table's spline)."""
    from sloshcase import motion as sm
    cfg = _cfg(tmp_path)
    m = mesh.for_tank("castellated", cfg.tank, cfg.cell_size, 2)
    p = case.parameters(cfg, m, static=False, t_end=1.0, write_interval=0.25)
    p["deltaT0"] = 0.005  # moveDynamicMesh steps by deltaT (no Courant number without a flow)
    c = tmp_path / "case"
    case.assemble(cfg, m, c, p)
    case.make_mesh(c, m)
    openfoam.run(["moveDynamicMesh", "-noFunctionObjects"], c, "moveDynamicMesh", timeout=120)
    r0 = _points(c / "constant" / "polyMesh" / "points")
    mo = sm.from_config(cfg.motion)
    piv = np.array([PIVOT[0], PIVOT[1]])
    checked = 0
    for t in (0.25, 0.5, 0.75, 1.0):
        f = c / f"{t:g}" / "polyMesh" / "points"
        assert f.is_file(), f"moveDynamicMesh wrote no points at t = {t:g}"
        r = _points(f)
        th = mo.pitch(t)[0]
        d = np.array([mo.offset(t), 0.0])
        R = np.array([[math.cos(th), math.sin(th)], [-math.sin(th), math.cos(th)]])
        rel = r0[:, [0, 2]] - piv
        want = piv + d + rel @ R.T
        err = np.abs(r[:, [0, 2]] - want).max()
        assert err < 1e-6, (t, err, math.degrees(th))
        assert np.abs(r[:, 1] - r0[:, 1]).max() < 1e-12  # y unchanged: a rotation about y
        checked += 1
    assert checked == 4


def _tilt_table(path, deg=4.0, t_ramp=1.5, t_end=4.0):
    """Tilt to ``deg`` degrees by a cosine ramp over ``t_ramp`` s, then hold (t, x = 0, pitch)."""
    tt = np.round(np.arange(0.0, t_end + 1e-9, 0.005), 6)
    th = np.where(tt < t_ramp, 0.5 * deg * (1.0 - np.cos(np.pi * tt / t_ramp)), deg)
    path.write_text("t,x,pitch\n" + "".join(f"{a!r},0,{b!r}\n" for a, b in zip(tt.tolist(), th.tolist())))
    return path


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_tilted_and_held_tank_at_rest(tmp_path):
    """akyildiz_2006_2d's tank (0.92 m x 0.62 m, 75 % full, pivot at the floor centre) at 20 mm (1,426 cells),
    tilted to 4 deg by a cosine ramp over 1.5 s and held to 3.5 s (about 12 s wall with the smoke test).  In the
    hold (t > 2 s) the liquid is at rest in the inertial frame, where the forces function object reports:
    Fz = -(liquid weight) and Fx = 0, both within the residual slosh; the wall probe at transducer 2 (+x wall,
    fixed to the tank) reads the hydrostatic pressure of its face's tilted depth (the +x end is lowered:
    a positive pitch; the wrong sign would read ~600 Pa less), transducer 8 (-x wall) is out of the water.
    Measured: mean Fx -0.07 N, max |Fx| 7.0 N (0.36 % of W = 1930 N), mean Fz / W + 1 = -2.1e-4; probe 2
    3184 Pa against 3171 Pa hydrostatic (+0.4 %), probe 8 at most 14 Pa.
    Without foam.nu_air = 1e-3 (the case's default) this run stops at t = 3.17 s (spurious air currents)."""
    table = _tilt_table(tmp_path / "tilt.csv")
    cfg = config.from_dict({"case": "akyildiz_2006_2d", "motion": {"table": str(table)},
                            "time": {"t_end": 3.5, "output_interval": 0.5}, "foam": {"cell_size": 0.02, "vtk": False}})
    assert cfg.foam.nu_air == 1e-3 and cfg.motion.pivot == [0.0, -0.31]
    out = tmp_path / "run"
    from foam_cases import runner
    s = runner.run(cfg, out, argv=["pytest"], log=lambda *_: None)
    assert s["status"] == "completed" and s["smoke_test"]["passed"] is True
    f = np.loadtxt(out / "forces.csv", delimiter=",", skiprows=1)
    W = cfg.liquid_weight
    hold = f[:, 0] > 2.0
    assert abs(f[hold, 2].mean()) < 2e-3 * W and np.abs(f[hold, 2]).max() < 1e-2 * W
    assert f[hold, 4].mean() == pytest.approx(-W, rel=1e-3)
    # wall pressure: the face of transducer 2 from its upright hydrostatic reading, then its tilted depth
    pr = np.loadtxt(out / "probes.csv", delimiter=",", skiprows=1)
    rho, g, th = cfg.fluid.rho, cfg.fluid.g, math.radians(4.0)
    i0 = np.searchsorted(pr[:, 0], 0.02)  # tilt 0.004 deg: upright (the first steps carry a start-up transient)
    z_level = cfg.z_water
    xp, zp = cfg.motion.pivot
    z_face = z_level - pr[i0, 1] / (rho * g)
    z_surface = zp + (z_level - zp) * math.cos(th)  # the level crosses the tank's centre line at the same depth
    z_face_tilted = zp - (0.46 - xp) * math.sin(th) + (z_face - zp) * math.cos(th)
    want = rho * g * (z_surface - z_face_tilted)
    hold_p = pr[:, 0] > 2.0
    assert pr[hold_p, 1].mean() == pytest.approx(want, rel=1e-2), (pr[hold_p, 1].mean(), want)
    assert np.abs(pr[hold_p, 2]).max() < 50.0  # transducer 8 is in the air (air hydrostatics and currents only)
