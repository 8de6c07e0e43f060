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
