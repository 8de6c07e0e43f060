"""The box's natural frequency (issue 13, "Tests"): MPS free decay of box_sway against linear theory
omega_1^2 = g k tanh(k h), k = pi / width; the same check on the VOF passes (tests/foam/test_box.py).

box_sway (width 1 m, water 0.3 m), l0 = 20 mm, 2D: 0.7 Hz, A = 10 mm, 0.5 s ramp, stopped at the first
crest after 1 s (t_s = 1.071 s), free to 6 s; f and zeta of Fx from t_s + T_1/2
(``compare.metrics.free_decay``, as ``scripts/damping_lab.py`` does).  f_1 = 0.7582 Hz.  Pass: f within
2 % of f_1 and zeta below 0.015, the cylinder's criteria (tests/mps/test_linear_physics.py; the VOF box at
20 mm: -0.02 %, zeta -0.0001).  Both MPS schemes fail today (issue 11), so the tests are
``xfail(strict=True, raises=AssertionError)`` with the numbers measured on 2026-12-16 (2 shared cores,
load average 5-6, NUMBA_NUM_THREADS=1) in the reason.  The longer protocol (ramp 0.5 s, stop 2 s, free to
10 s) measured default f = 0.9013 Hz (+18.9 %), zeta 0.046 and corrected_ops f = 0.7855 Hz (+3.6 %), zeta
0.017.
"""
import pytest

from compare import metrics
from compare.natural import box_frequency
from mps.physics.motion import stop_instant
from mps.run import Simulation, resolve_config

F, RAMP, STOP, T_END = 0.7, 0.5, 1.0, 6.0


def _free_decay(scheme):
    mps = {"dx": 0.02}
    if scheme:
        mps["scheme"] = scheme
    cfg = resolve_config("box_sway", [{"mps": mps, "time": {"t_end": T_END, "output_interval": 0.0},
                                       "motion": {"frequency": F, "ramp_time": RAMP, "stop_time": STOP}}])
    res = Simulation(cfg).run(None, progress=False)
    f1 = box_frequency(cfg.tank.width, cfg.tank.depth, cfg.fluid.g)
    assert f1 == pytest.approx(0.7582, abs=1e-4)
    return f1, metrics.free_decay(res.times, res.forces[:, 0], stop_instant(STOP, F, RAMP) + 0.5 / f1, f1)


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "issue 11: box_sway free decay at l0 = 20 mm, mps.scheme = corrected_ops: f = 0.7921 Hz (+4.5 % from "
    "f1 = 0.7582 Hz), zeta = 0.041 (VOF 20 mm: -0.02 %, -0.0001); 64 s wall"))
def test_box_natural_frequency_corrected_ops():
    f1, r = _free_decay("corrected_ops")
    assert abs(r.frequency / f1 - 1) < 0.02 and r.damping_ratio < 0.015, (r.frequency, f1, r.damping_ratio)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "issue 11: box_sway free decay at l0 = 20 mm, default scheme: f = 0.8938 Hz (+17.9 % from f1 = "
    "0.7582 Hz), zeta = 0.058 (VOF 20 mm: -0.02 %, -0.0001); 83 s wall"))
def test_box_natural_frequency_default_scheme():
    f1, r = _free_decay(None)
    assert abs(r.frequency / f1 - 1) < 0.02 and r.damping_ratio < 0.015, (r.frequency, f1, r.damping_ratio)
