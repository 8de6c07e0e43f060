"""scripts/harmonic_fit.py (issue 11): the harmonic fit, its windows and the tank's energy input per cycle on a
synthetic run folder whose answers are known in closed form."""
import importlib.util
import json
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("harmonic_fit", ROOT / "scripts" / "harmonic_fit.py")
hf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hf)

F, A, F1, PHI = 1.2, 0.015, 200.0, -75.0  # Hz, m, N, deg


def _run(tmp_path):
    t = np.arange(1, 12001) * 5e-4  # 6 s at 0.5 ms
    w = 2 * math.pi * F
    x = A * np.sin(w * t)
    fx = F1 * np.sin(w * t + math.radians(PHI)) + 30.0 * np.sin(2 * w * t)
    np.savetxt(tmp_path / "forces.csv", np.c_[t, x, fx, 0 * t, -800 + 0 * t], delimiter=",",
               header="t,x_tank,Fx,Fy,Fz", comments="")
    return tmp_path


def test_fit_and_windows_give_the_first_harmonic_and_its_phase(tmp_path, capsys):
    run = _run(tmp_path)
    hf.main([str(run), "--freq", str(F), "--t0", "1", "--t1", "5.9"])
    out = json.loads(capsys.readouterr().out)
    assert abs(out["Fx"]["first"] - F1) < 1e-6 * F1 and out["Fx"]["phase_deg"] == PHI
    assert abs(out["Fx"]["second"] - 30.0) < 1e-6 * 30
    hf.main([str(run), "--freq", str(F), "--windows", "--t1", "5.9"])
    rows = [json.loads(r) for r in capsys.readouterr().out.splitlines()]
    assert len(rows) == int(5.9 * F) - 1  # two-period windows starting every period
    assert all(abs(r["Fx"]["first"] - F1) < 1e-3 * F1 and abs(r["Fx"]["phase_deg"] - PHI) <= 0.1 for r in rows)


def test_energy_input_per_cycle_is_minus_pi_a_f1_sin_phi(tmp_path, capsys):
    run = _run(tmp_path)
    hf.main([str(run), "--freq", str(F), "--power", "--t1", "6"])
    w = json.loads(capsys.readouterr().out)["energy_input_J_per_cycle"]
    exact = -math.pi * A * F1 * math.sin(math.radians(PHI))  # the 2F part does no work over a period
    assert len(w) == 7
    # the first period starts at the first sample (0.5 ms late): leave it out
    np.testing.assert_allclose(w[1:], exact, rtol=1e-5)
