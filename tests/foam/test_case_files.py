"""Template dictionaries and the one parameters file Python writes into them."""
import math
import re

import numpy as np
import pytest

from foam_cases import case, config, dictionary, mesh, results
from sloshcase.motion import sway_displacement


def _params(**over):
    cfg = config.from_dict({"case": "cylinder_sway_2d", **over})
    m = mesh.castellated(cfg.tank.radius, cfg.tank.length, cfg.tank.fill, cfg.cell_size, 2)
    return cfg, m, case.parameters(cfg, m, static=False, t_end=cfg.time.t_end, write_interval=cfg.write_interval)


def _read_params(text):
    return dict(re.findall(r"^(\w+)\s+(.+);$", text, flags=re.M))


def test_parameters_file_carries_the_configuration():
    cfg, m, p = _params(motion={"frequency": 1.1, "amplitude": 0.02}, time={"t_end": 3.0, "output_interval": 0.1},
                        fluid={"rho": 998.0, "nu": 1.1e-6, "g": 9.8}, foam={"max_co": 0.3})
    d = _read_params(dictionary.write_parameters(p))
    assert float(d["swayOmega"]) == pytest.approx(2 * math.pi * 1.1, rel=1e-15)
    assert d["swayAmplitude"] == "(0.02 0.0 0.0)"
    assert d["gravity"] == "(0.0 0.0 -9.8)"
    assert float(d["tEnd"]) == 3.0 and float(d["writeDt"]) == 0.1 and float(d["maxCo"]) == 0.3
    assert float(d["rhoWater"]) == 998.0 and float(d["nuWater"]) == 1.1e-6
    assert d["motionFunction"] == "oscillatingLinearMotion"
    assert d["dynamicFvMesh"] == "dynamicMotionSolverFvMesh"
    assert d["fillBoxMax"].endswith(" 0.0)")  # half full: water line z = 0


def test_ramp_selects_tabulated_motion():
    cfg, m, p = _params(motion={"ramp_time": 1.0})
    assert p["motionFunction"] == "tabulated6DoFMotion"


def test_every_template_macro_is_defined():
    _, _, p = _params()
    for dim in (2, 3):
        for f in case.template_dir(dim).rglob("*"):
            if f.is_file():
                for name in re.findall(r"\$(\w+)", f.read_text()):
                    assert name in p or name in ("FOAM_CASE", "p_rgh"), f"{f}: ${name} not in caseParameters"


def test_2d_and_3d_templates_differ_only_by_empty_patches():
    t2, t3 = case.template_dir(2), case.template_dir(3)
    files2 = sorted(p.relative_to(t2) for p in t2.rglob("*") if p.is_file())
    files3 = sorted(p.relative_to(t3) for p in t3.rglob("*") if p.is_file())
    assert files2 == files3
    for rel in files2:
        a = (t2 / rel).read_text().replace("(2D x-z slab)", "")
        b = (t3 / rel).read_text().replace("(3D cylinder)", "")
        if rel.parts[0] == "0":
            a = re.sub(r"    (front|back)\n    \{\n        type            empty;\n    \}\n", "", a)
        assert a == b, rel


@pytest.mark.parametrize("bad", ["a;b", "$x", "#include", "x y", "(1 2)", "dynamicMotionSolverFvMesh;"])
def test_dictionary_rejects_unknown_words(bad):
    with pytest.raises(dictionary.DictionaryValueError):
        dictionary.format_value("k", bad)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), (1.0, float("nan"), 0.0), None, b"1"])
def test_dictionary_rejects_non_finite_or_non_numbers(bad):
    with pytest.raises(dictionary.DictionaryValueError):
        dictionary.format_value("k", bad)


def test_motion_table_uses_the_shared_motion_formula():
    cfg = config.from_dict({"case": "cylinder_sway_2d", "motion": {"ramp_time": 0.8, "frequency": 1.2}, "time": {"t_end": 2.0}})
    text = case.motion_table(cfg, 2.0)
    n = int(text.split("\n", 1)[0])
    rows = re.findall(r"^\(([-0-9.e+]+) \(\(([-0-9.e+]+) 0 0\) \(0 0 0\)\)\)$", text, flags=re.M)
    assert len(rows) == n
    t = np.array([float(r[0]) for r in rows])
    x = np.array([float(r[1]) for r in rows])
    assert t[0] == 0 and t[-1] >= 2.0 and np.all(np.diff(t) <= 1e-3 + 1e-12)
    ref = np.array([sway_displacement(ti, 0.015, 1.2, 0.8) for ti in t])
    assert np.max(np.abs(x - ref)) < 1e-12
    assert x[0] == 0


def test_force_dat_both_formats(tmp_path):
    d = tmp_path / "postProcessing" / "forces" / "0"
    d.mkdir(parents=True)
    (d / "force.dat").write_text(
        "# Force\n# Time  (total_x total_y total_z) (pressure_x ...)\n"
        "0.001\t(1.5 0 -8.5)\t(1.5 0 -8.5)\t(1e-4 0 0)\n"
        "0.002 2.5 0 -8.4 2.5 0 -8.4 0 0 0\n"  # v2206+ columns
        "0.003\t(3.5 0 -8.3")  # truncated last line of a killed run
    tab = results.forces_table(tmp_path, 94.0, 0.015, 1.2, 0.0)
    assert tab.shape == (2, 5)
    assert tab[:, 2] == pytest.approx([1.5 * 94, 2.5 * 94])
    assert tab[0, 1] == pytest.approx(0.015 * math.sin(2 * math.pi * 1.2 * 0.001))
    out = tmp_path / "forces.csv"
    results.write_forces_csv(tab, out)
    assert out.read_text().splitlines()[0] == "t,x_tank,Fx,Fy,Fz"
    assert results.read_forces_csv(out) == pytest.approx(tab)


def test_retype_patches(tmp_path):
    b = tmp_path / "boundary"
    b.write_text("3\n(\n    walls\n    {\n        type            patch;\n        physicalType    patch;\n"
                 "        nFaces 4;\n    }\n    front\n    {\n        type patch;\n    }\n    back\n    {\n"
                 "        type patch;\n    }\n)\n")
    case.retype_patches(b, {"walls": "wall", "front": "empty", "back": "empty"})
    t = b.read_text()
    assert re.search(r"walls\s*\{\s*type\s+wall;\s*physicalType\s+wall;", t)
    assert t.count("type empty;") == 2


def test_stop_time_tabulates_a_tank_that_stops():
    """motion.stop_time: the table follows the shared formula and holds still after the stop."""
    from sloshcase.motion import stop_instant
    cfg, m, p = _params(motion={"stop_time": 2.0, "frequency": 1.0}, time={"t_end": 4.0})
    assert p["motionFunction"] == "tabulated6DoFMotion"
    text = case.motion_table(cfg, 4.0)
    rows = re.findall(r"^\(([-0-9.e+]+) \(\(([-0-9.e+]+) 0 0\) \(0 0 0\)\)\)$", text, flags=re.M)
    t = np.array([float(r[0]) for r in rows])
    x = np.array([float(r[1]) for r in rows])
    ts = stop_instant(2.0, 1.0, 0.0)
    assert ts == pytest.approx(2.25)
    ref = np.array([sway_displacement(ti, 0.015, 1.0, 0.0, 2.0) for ti in t])
    assert np.max(np.abs(x - ref)) < 1e-12
    assert np.all(x[t >= ts] == pytest.approx(0.015, abs=1e-12))


def test_stop_time_inside_the_ramp_is_refused():
    with pytest.raises(config.ConfigError, match="motion.stop_time"):
        config.from_dict({"case": "cylinder_sway_2d", "motion": {"ramp_time": 1.0, "stop_time": 0.5}})


ROW = re.compile(r"^\(([-0-9.e+]+) \(\(([-0-9.e+]+) 0 ([-0-9.e+]+)\) \(0 0 0\)\)\)$", flags=re.M)


def test_case_directory_with_a_motion_table(tmp_path):
    """[motion] kind = "table" with x and z columns: the case folder's constant/motion.dat is the
    spline of the shared motion object (sloshcase.motion), as displacement from the t = 0 position."""
    from sloshcase import motion as sm

    tt = np.linspace(0.0, 1.5, 31)
    x = 0.01 * np.sin(4.0 * tt) + 0.002  # starts away from 0: the tank is placed there at t = 0
    z = 0.003 * (1 - np.cos(3.0 * tt))
    csv = tmp_path / "motion.csv"
    csv.write_text("t,x,z\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(tt, x, z)))
    cfg, m, p = _params(motion={"kind": "table", "table": str(csv)}, time={"t_end": 1.5, "output_interval": 0.5})
    assert p["motionFunction"] == "tabulated6DoFMotion" and p["dynamicFvMesh"] == "dynamicMotionSolverFvMesh"
    case.assemble(cfg, m, tmp_path / "case", p)
    text = (tmp_path / "case" / "constant" / "motion.dat").read_text()
    rows = ROW.findall(text)
    assert len(rows) == int(text.split("\n", 1)[0]) > 1000
    t = np.array([float(r[0]) for r in rows])
    dx = np.array([float(r[1]) for r in rows])
    dz = np.array([float(r[2]) for r in rows])
    assert t[0] == 0 and t[-1] >= 1.5 and np.all(np.diff(t) <= 1e-3 + 1e-12)
    mo = sm.from_config(cfg.motion)
    assert dx[0] == 0 and dz[0] == 0
    assert np.max(np.abs(dx - np.array([mo.position(ti) - mo.position(0.0) for ti in t]))) < 1e-12
    assert np.max(np.abs(dz - np.array([mo.heave(ti)[0] - mo.heave(0.0)[0] for ti in t]))) < 1e-12
    # and the spline is the table's motion: at the rows themselves it passes through them
    for ti, xi, zi in zip(tt[::5], x[::5], z[::5]):
        assert mo.position(ti) == pytest.approx(xi, abs=1e-15) and mo.heave(ti)[0] == pytest.approx(zi, abs=1e-15)
    head = (tmp_path / "case" / "system" / "caseParameters").read_text()
    assert "table " in head and "31 rows" in head


def test_phase_selects_the_table_from_the_crest():
    cfg, m, p = _params(motion={"phase": math.pi / 2}, time={"t_end": 1.0})
    assert p["motionFunction"] == "tabulated6DoFMotion"
    rows = ROW.findall(case.motion_table(cfg, 1.0))
    t = np.array([float(r[0]) for r in rows])
    dx = np.array([float(r[1]) for r in rows])
    w = 2 * math.pi * cfg.motion.frequency
    assert np.max(np.abs(dx - 0.015 * (np.cos(w * t) - 1.0))) < 1e-12  # x(t) - x(0), x = A cos(omega t)


def test_forces_table_reports_the_tables_x(tmp_path):
    d = tmp_path / "postProcessing" / "forces" / "0"
    d.mkdir(parents=True)
    (d / "force.dat").write_text("0.25\t(1 0 -8)\t(1 0 -8)\t(0 0 0)\n0.5\t(2 0 -8)\t(2 0 -8)\t(0 0 0)\n")
    tt = np.linspace(0.0, 1.0, 11)
    csv = tmp_path / "m.csv"
    csv.write_text("t,x\n" + "".join(f"{float(a)!r},{0.01 * float(a) ** 2!r}\n" for a in tt))
    cfg = config.from_dict({"case": "cylinder_sway_2d", "motion": {"kind": "table", "table": str(csv)},
                            "time": {"t_end": 1.0}})
    tab = results.forces_table(tmp_path, 1.0, motion=cfg.motion)
    assert tab[:, 1] == pytest.approx([0.01 * 0.25 ** 2, 0.01 * 0.5 ** 2], abs=1e-15)  # a quadratic: exact


def test_gauge_columns_and_the_gauges_table(tmp_path):
    """output.gauges: each gauge's probes are the centres of its vertical cell column; gauges_table turns
    the probes' alpha into z = z_lo + sum(alpha dz) (here from a synthetic probes file)."""
    cfg, m, p = _params(output={"gauges": [[0.0], [0.15]]})
    assert p["gaugesEnabled"] is True
    cols = case.gauge_columns(m, cfg.gauges)
    h = m.cell_size
    for c, xg in zip(cols, (0.0, 0.15)):
        pts = np.array(c["points"])
        assert np.all(np.abs(pts[:, 0] - xg) <= 0.5 * h + 1e-12) and np.all(np.diff(pts[:, 2]) == pytest.approx(h))
        assert c["dz"] == pytest.approx([h] * len(c["dz"]))
        # the castellated column: cells whose centre is inside the circle, bottom to top
        zb = -math.sqrt(cfg.tank.radius ** 2 - pts[0, 0] ** 2)
        assert zb <= pts[0, 2] < zb + h and c["z_lo"] == pytest.approx(pts[0, 2] - 0.5 * h)
    assert len(p["gaugeLocations"]) == sum(len(c["dz"]) for c in cols)
    case.assemble(cfg, m, tmp_path / "case", p)
    d = tmp_path / "case" / "postProcessing" / "gauges" / "0"
    d.mkdir(parents=True)
    n0, n1 = len(cols[0]["dz"]), len(cols[1]["dz"])
    # t = 0.1: gauge 0 full below z = 0 (the water line is a face), gauge 1 with 2.5 cells more water
    a0 = [1.0 if pt[2] < 0 else 0.0 for pt in cols[0]["points"]]
    a1 = [1.0 if pt[2] < 0 else 0.0 for pt in cols[1]["points"]]
    k = next(i for i, pt in enumerate(cols[1]["points"]) if pt[2] > 0)
    a1[k], a1[k + 1], a1[k + 2] = 1.0, 1.0, 0.5
    (d / "alpha.water").write_text("# Probe 0 (0 0 0)\n#  Time\n" + "0.1 " + " ".join(map(str, a0 + a1)) + "\n"
                                   + "0.2 " + " ".join(["1"] * (n0 + n1 - 1)) + "\n")  # a truncated row: dropped
    g = results.gauges_table(tmp_path / "case")
    assert g.shape == (1, 3)
    assert g[0, 1] == pytest.approx(0.0, abs=1e-12) and g[0, 2] == pytest.approx(2.5 * h, abs=1e-12)
    results.write_gauges_csv(g, tmp_path / "gauges.csv")
    assert (tmp_path / "gauges.csv").read_text().splitlines()[0] == "t,z_0,z_1"


def test_gauges_need_the_castellated_mesh_and_a_place_inside():
    with pytest.raises(config.ConfigError, match="foam.mesh.*castellated.*output.gauges"):
        config.from_dict({"case": "cylinder_sway_2d", "foam": {"mesh": "ogrid"}, "output": {"gauges": [[0.1]]}})
    with pytest.raises(config.ConfigError, match=r"output.gauges x = 0.24.*\|x\| < 0.235"):
        config.from_dict({"case": "cylinder_sway_2d", "output": {"gauges": [[0.24]]}})


def test_gauge_columns_in_3d_pick_the_cells_at_the_gauges_y():
    cfg = config.from_dict({"case": "cylinder_sway", "output": {"gauges": [[0.1, 0.3], [-0.05, -0.2]]}})
    m = mesh.castellated(cfg.tank.radius, cfg.tank.length, cfg.tank.fill, cfg.cell_size, 3)
    for col, (xg, yg) in zip(case.gauge_columns(m, cfg.gauges), cfg.gauges):
        pts = np.array(col["points"])
        assert np.all(np.abs(pts[:, 0] - xg) <= 0.5 * m.cell_size + 1e-12)
        hy = cfg.tank.length / round(cfg.tank.length / m.cell_size)  # the cells' extent along the axis
        assert np.ptp(pts[:, 1]) == 0 and abs(pts[0, 1] - yg) <= 0.5 * hy + 1e-12
        assert np.all(np.diff(pts[:, 2]) > 0) and sum(col["dz"]) == pytest.approx(pts[-1, 2] - pts[0, 2] + m.cell_size)
