"""Faltinsen et al. 2000 sway case (issue 13): the data file, the scoring of scripts/validate_faltinsen.py,
and (slow) the case run by both solvers through the script."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from foam_cases import openfoam

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("validate_faltinsen", ROOT / "scripts" / "validate_faltinsen.py")
vf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vf)


def test_data_file_has_provenance_and_units():
    head = [line for line in (ROOT / "data" / "faltinsen2000_sway_wave.csv").read_text().splitlines()[:5]]
    assert "Faltinsen et al. 2000" in head[0] and "pypr/pysph" in head[2] and "Units" in head[3]
    assert head[4] == "t_s,elevation_m"
    d = vf.read_data()
    assert d.shape == (171, 2) and np.all(np.diff(d[:, 0]) >= 0)  # digitised: a few repeated times
    assert d[0, 0] == pytest.approx(0.101) and d[-1, 0] == pytest.approx(9.892)
    assert np.abs(d[:, 1]).max() < 0.2  # metres: a 32 mm sway in a 0.6 m deep tank


def test_score_definitions():
    data = np.column_stack([np.linspace(0.1, 9.9, 50), 0.05 * np.sin(np.linspace(0.1, 9.9, 50) * 2 * math.pi / 1.3)])
    t = np.linspace(0, 10, 2001)
    exact = 0.05 * np.sin(2 * math.pi * t / 1.3)
    s = vf.score(t, exact, data)
    assert s["rel_l2"] < 1e-3 and s["corr"] > 0.9999 and s["n"] == 50
    half = vf.score(t, 0.5 * exact, data)  # half the amplitude: L2 0.5, still perfectly correlated
    assert half["rel_l2"] == pytest.approx(0.5, rel=1e-3) and half["corr"] > 0.9999
    flip = vf.score(t, -exact, data)
    assert flip["rel_l2"] == pytest.approx(2.0, rel=1e-3) and flip["corr"] < -0.9999
    short = vf.score(t[t <= 4], exact[t <= 4], data)  # only the data within the simulated time
    assert short["t1"] <= 4 and short["n"] < 50
    with pytest.raises(ValueError):
        vf.score(t[t < 0.2], exact[t < 0.2], data)


def _check_run(tmp_path, solver):
    out, rep = tmp_path / "runs", tmp_path / "faltinsen.md"
    assert vf.main(["--solver", solver, "--t-end", "1.5", "--out", str(out), "--report", str(rep)]) == 0
    run = next(out.iterdir())
    g = np.loadtxt(run / "gauges.csv", delimiter=",", skiprows=1)
    assert g.shape[1] == 3 and np.all(np.isfinite(g))
    # at the start both gauges read the still level within half a spacing
    assert np.all(np.abs(g[0, 1:] - vf.Z_STILL) <= 0.5 * 0.02 + 1e-9)
    text = rep.read_text()
    assert text.count(f"| {solver} |") == 2 and "rel. L2" in text


@pytest.mark.slow
def test_faltinsen_mps_run(tmp_path):
    _check_run(tmp_path, "mps")


@pytest.mark.slow
@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_faltinsen_foam_run(tmp_path):
    _check_run(tmp_path, "foam")
