"""Issue 11's small-amplitude check: A = 1.5 mm, 1.0 Hz sway of the half-full 2D cylinder from an
impulsive start, MPS force against undamped linear theory.

    .venv/bin/python scripts/small_amplitude.py --dx 0.01 --t-end 4 [--set mps.scheme=corrected_ops ...]

Prints one JSON line:
* impulse_err: start impulse over the first 0.05 cycle against theory's (the jump plus the integral);
* peak_lp / peak_theory / peak_err, corr, l2: forces.csv Fx low-passed at 10 Hz after t = 0.02 s
  (compare.metrics.lowpass) against compare.theory.force_history (6 modes, R = 0.235 m, L = 0.94 m)
  over t > 0.05 s (issue 11: peak within 5 %, correlation >= 0.97);
* fit: a least-squares fit over t > 0.3 s of the low-passed force (and of theory's) to a forced
  sine at the sway frequency plus one damped free mode, A_f sin(w t + p_f) + A_n exp(-zeta w_n t) sin(w_n t + p_n):
  it separates a forced-response error from a free-mode frequency or damping error.
"""
from __future__ import annotations

import argparse
import json
import math

import numpy as np
from scipy.optimize import least_squares

from compare import metrics
from compare import theory as th
from mps import config as C
from mps.run import Simulation, resolve_config

R, FILL, L = 0.235, 0.5, 0.94
F, A = 1.0, 0.0015


def _fit(t, y, freq=F):
    w = 2 * np.pi * freq

    def model(p):
        a1, b1, a2, b2, f2, z = p
        w2 = 2 * np.pi * f2
        return (a1 * np.sin(w * t) + b1 * np.cos(w * t)
                + np.exp(-z * w2 * t) * (a2 * np.sin(w2 * t) + b2 * np.cos(w2 * t)))

    r = least_squares(lambda p: model(p) - y, [10, 0, 5, 0, 1.2, 0.0],
                      bounds=([-1e3] * 4 + [1.0, -0.1], [1e3] * 4 + [1.5, 0.2]))
    a1, b1, a2, b2, f2, z = r.x
    return {"forced": round(math.hypot(a1, b1), 3), "forced_phase_deg": round(math.degrees(math.atan2(b1, a1)), 1),
            "free": round(math.hypot(a2, b2), 3), "f_free": round(f2, 4), "zeta_free": round(z, 4),
            "rms_residual": round(float(np.std(r.fun)), 3)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=4.0)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--amplitude", type=float, default=A,
                    help="sway amplitude [m] (default the issue's 1.5 mm; others show how the error scales with the wave)")
    ap.add_argument("--freq", type=float, default=F,
                    help="sway frequency [Hz] (default the issue's 1.0 Hz; the low-pass is at 10 times it)")
    ap.add_argument("--trace", default="", help="also write t, the raw and low-passed Fx and theory's to this .npz")
    a = ap.parse_args(argv)
    if not 0.0 < a.amplitude <= 0.05:
        ap.error(f"--amplitude: 0 < A <= 0.05 m (a linear-theory check), got {a.amplitude}")
    if not 0.1 <= a.freq <= 1.15:
        ap.error(f"--freq: 0.1 <= f <= 1.15 Hz (below the first mode's 1.197 Hz, so the fit can separate the two), got {a.freq}")
    amp, freq = a.amplitude, a.freq
    modes = th.cylinder_theory(R, FILL, n_modes=6).modes
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": a.dx}, "time": {"output_interval": 0.0, "t_end": a.t_end},
                                               "motion": {"frequency": freq, "amplitude": amp}}]
                         + [C.parse_override(s) for s in a.set])
    res = Simulation(cfg).run(None, progress=False)
    t, fx = res.times, res.forces[:, 0]
    span = 0.05 / freq
    ts = np.linspace(0.0, span, 2001)
    fts, jump = th.force_history(modes, ts, amp, freq, length=L)
    imp = metrics.start_impulse(t, fx, span) / (jump + np.trapezoid(fts, ts)) - 1
    k = t > 0.02
    tk, lp = t[k], metrics.lowpass(t[k], fx[k], 10 * freq)
    m = tk > 0.05
    ft, _ = th.force_history(modes, tk[m], amp, freq, length=L)
    out = {"dx": a.dx, "amplitude": amp, "freq": freq, "t_end": a.t_end, "set": a.set, "impulse_err": round(float(imp), 4),
           "l2": round(float(np.linalg.norm(lp[m] - ft) / np.linalg.norm(ft)), 3),
           "corr": round(float(np.corrcoef(lp[m], ft)[0, 1]), 4),
           "peak_lp": round(float(np.max(np.abs(lp[m]))), 2), "peak_theory": round(float(np.max(np.abs(ft))), 2),
           "raw_peak": round(float(np.max(np.abs(fx[k][m]))), 1)}
    out["peak_err"] = round(out["peak_lp"] / out["peak_theory"] - 1, 4)
    if a.t_end > 2.0:
        q = tk > 0.3
        ftq, _ = th.force_history(modes, tk[q], amp, freq, length=L)
        out["fit"] = {"mps": _fit(tk[q], lp[q], freq), "theory": _fit(tk[q], ftq, freq)}
    if a.trace:
        np.savez(a.trace, t=tk[m], raw=fx[k][m], lowpass=lp[m], theory=ft)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
