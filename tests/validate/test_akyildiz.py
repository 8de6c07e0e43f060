"""Akyildiz & Unal 2006 pitched tank (issue 13's pitch case, 2D section): the data file, the motion table, the
scoring of scripts/validate_akyildiz.py, and a coarse MPS run (l0 = 20 mm, 4 s; slow) against the transducers.

Criteria of the coarse run, a sanity band for a coarse resolution, stated here after the first 20 mm run had been
seen (its numbers below; the band is not fitted to them): correlation r >= 0.9 with the data at both transducers
(the pressure follows the pitch and the slosh), first-harmonic amplitude (omega = 2 rad/s) within 25 % of the
experiment's, its phase within 20 degrees.  The mean level is reported, not asserted: both solvers' setups (PySPH's
transducer heights and fill) sit 0.2-0.3 kPa below the data's mean (BENCHMARKS.md, "Akyildiz").
Measured at 20 mm, 4 s (smoothed): transducer 2 r 0.993, amplitude -10 %, phase -3 deg, offset -0.29 kPa;
transducer 8 r 0.983, amplitude -1 %, phase -10 deg, offset -0.25 kPa (25 s wall, 2 threads)."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from sloshcase import motion as sm

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("validate_akyildiz", ROOT / "scripts" / "validate_akyildiz.py")
va = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(va)


def test_data_file_has_provenance_and_units():
    lines = va.DATA.read_text().splitlines()
    assert "Akyildiz & Unal 2006" in lines[0] and "33:2135" in lines[0]
    assert "pypr/pysph" in lines[1] and "BSD-3" in lines[1] and "Units" in lines[4] and lines[5] == "transducer,t,p_kpa"
    d = va.read_data()
    assert sorted(d) == [2, 8] and [len(d[k][0]) for k in (2, 8)] == [27, 26]
    src = Path("/work/shared/reference-data")
    if src.is_dir():  # the rows are the source files' rows, unchanged
        for k in (2, 8):
            s = np.loadtxt(src / f"pysph_akyildiz_unal2006_pitch_probe{k}.txt")
            assert np.array_equal(s[:, 0], d[k][0]) and np.array_equal(s[:, 1], d[k][1])


def test_motion_table_is_the_sine_the_driver_writes(tmp_path):
    va.write_motion(tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_bytes() == va.MOTION.read_bytes()
    mo = sm.TableMotion.from_csv(va.MOTION)
    assert mo.has_pitch and not mo.has_heave and mo.speed_bound() == 0.0
    th0 = math.radians(va.THETA0_DEG)
    for t in np.random.default_rng(3).uniform(0.0, 11.9, 40):
        th, om, al = mo.pitch(float(t))
        assert th == pytest.approx(th0 * math.sin(2 * t), abs=1e-9)
        assert om == pytest.approx(2 * th0 * math.cos(2 * t), abs=1e-6)
        assert al == pytest.approx(-4 * th0 * math.sin(2 * t), abs=1e-3)


def test_score_definitions_on_synthetic_signals():
    t = np.linspace(0.0, 10.0, 10001)
    sig = 3.0 + 0.4 * np.sin(2.0 * t + 0.3) + 0.1 * np.sin(4.0 * t)
    te = np.linspace(0.2, 9.8, 27)
    pe = np.interp(te, t, sig)
    s = va.score(t, sig, te, pe)
    assert s["rel_l2"] == pytest.approx(0.0, abs=1e-12) and s["corr"] == pytest.approx(1.0, abs=1e-12)
    assert s["phase_deg"] == pytest.approx(0.0, abs=1e-9) and s["amp_err"] == pytest.approx(0.0, abs=1e-12)
    assert s["n"] == int(np.sum(te >= va.T_SKIP))
    # 0.1 s earlier = 0.2 rad = 11.46 deg ahead; 20 % stronger oscillation; 0.3 kPa lower level
    lead = va.score(t, 2.7 + 0.48 * np.sin(2.0 * (t + 0.1) + 0.3) + 0.1 * np.sin(4.0 * (t + 0.1)), te, pe)
    assert lead["phase_deg"] == pytest.approx(math.degrees(0.2), abs=0.5)
    assert lead["amp_err"] == pytest.approx(0.2, abs=0.03) and lead["offset"] == pytest.approx(-0.3, abs=0.02)
    whole = t <= 3 * math.pi  # three whole periods: the fit is the Fourier coefficient
    c0, amp, ph = va.harmonic(t[whole], sig[whole])
    assert (c0, amp, ph) == pytest.approx((3.0, 0.4, 0.3), abs=2e-3)


def test_case_geometry_probes_and_pivot():
    from mps.run import resolve_config

    cfg = resolve_config("akyildiz_2006", [])
    t = cfg.tank
    assert (t.width, t.height, t.length, t.fill) == (0.92, 0.62, 0.46, 0.75)
    assert cfg.motion.pivot == [0.0, -0.31] and cfg.tank_motion.has_pitch
    # transducers 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, 0.45 m)
    assert np.allclose(cfg.output.probes, [[0.46, 0.0, -0.14], [-0.46, 0.0, 0.14]])
    assert cfg.fluid_depth == pytest.approx(0.465)


@pytest.mark.slow
def test_coarse_mps_run_follows_the_transducers(tmp_path):
    out, rep = tmp_path / "runs", tmp_path / "aky.md"
    assert va.main(["--solver", "mps", "--dx", "0.02", "--t-end", "4", "--out", str(out), "--report", str(rep)]) == 0
    run = next(out.iterdir())
    ev = va.evaluate(run, "mps", va.read_data())
    text = rep.read_text()
    assert "first harmonic" in text and text.count("| mps |") == 1 + 2 * 2
    assert (tmp_path / "aky.png").is_file()
    for k in (2, 8):
        v = ev["scores"]["smoothed"][k]
        assert v["corr"] >= 0.9 and abs(v["amp_err"]) <= 0.25 and abs(v["phase_deg"]) <= 20, (k, v)
