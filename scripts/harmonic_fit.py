"""First and second harmonics of a run's wave gauges and force at the forcing frequency (issue 11, session 11).

    python scripts/harmonic_fit.py RUN --freq 1.2 [--t0 4] [--t1 9.8]
    python scripts/harmonic_fit.py RUN --freq 1.2 --windows [--cycles 2]     (session 12)
    python scripts/harmonic_fit.py RUN --freq 1.2 --power                    (session 12)

Least-squares fit of a mean and the F and 2F harmonics over t0 to the last whole cycle before t1; the phase is
against x_tank = A sin(2 pi F t) (negative: lagging).  Reads RUN/gauges.csv (if present) and RUN/forces.csv, of either
solver (the shared run-folder schema).  Prints one JSON line.

``--windows``: the same fit over consecutive windows of ``--cycles`` forcing periods, each starting one period after
the last, from t = 0 to t1.  It shows how the response's amplitude and phase build up from the start (one JSON line per
window).

``--power``: the energy the tank puts into the liquid in each forcing period, W_k = -int Fx u_tank dt over
[k T, (k + 1) T], with u_tank from x_tank (central differences) and Fx the force of the liquid on the tank (SPEC).
At a steady state W_k is what the liquid dissipates per cycle.  For Fx = F1 sin(w t + phi) and x_tank = A sin(w t),
W = -pi A F1 sin(phi).  Units: J for the whole tank (forces.csv holds the whole tank's force).
"""
import argparse
import json
from pathlib import Path

import numpy as np


def harmonics(t, y, freq, t0, t1):
    w = 2 * np.pi * freq
    period = 1.0 / freq
    t_end = t0 + int((t1 - t0) / period) * period
    m = (t >= t0) & (t <= t_end) & np.isfinite(y)
    t, y = t[m], y[m]
    a = np.c_[np.ones_like(t), np.sin(w * t), np.cos(w * t), np.sin(2 * w * t), np.cos(2 * w * t)]
    c, *_ = np.linalg.lstsq(a, y, rcond=None)
    return {"first": float(np.hypot(c[1], c[2])), "phase_deg": round(float(np.degrees(np.arctan2(c[2], c[1]))), 1),
            "second": float(np.hypot(c[3], c[4])), "mean": float(c[0]), "max": float(y.max()), "min": float(y.min())}


def energy_input(t, x_tank, fx, freq, t1):
    """Per forcing period k (whole periods before t1): W_k = -int Fx u_tank dt [J], trapezoidal on the samples, the
    integrand interpolated at the period's ends (a period that starts before the first sample starts there)."""
    u = np.gradient(x_tank, t)
    p = -fx * u
    period = 1.0 / freq
    out = []
    k = 0
    while (k + 1) * period <= t1 + 1e-9:
        a, b = max(k * period, t[0]), min((k + 1) * period, t[-1])
        m = (t > a) & (t < b)
        tt = np.r_[a, t[m], b]
        out.append(float(np.trapezoid(np.r_[np.interp(a, t, p), p[m], np.interp(b, t, p)], tt)))
        k += 1
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--freq", type=float, required=True, help="forcing frequency F [Hz]")
    ap.add_argument("--t0", type=float, default=4.0)
    ap.add_argument("--t1", type=float, default=9.8)
    ap.add_argument("--windows", action="store_true", help="fit over consecutive windows from t = 0 (one line each)")
    ap.add_argument("--cycles", type=int, default=2, help="--windows: window length in forcing periods")
    ap.add_argument("--power", action="store_true", help="the tank's energy input per forcing period [J]")
    a = ap.parse_args(argv)
    f = np.genfromtxt(a.run / "forces.csv", delimiter=",", names=True)
    if a.power:
        w = energy_input(f["t"], f["x_tank"], f["Fx"], a.freq, min(a.t1, float(f["t"][-1])))
        print(json.dumps({"run": str(a.run), "freq": a.freq, "energy_input_J_per_cycle": [round(x, 4) for x in w]}))
        return
    if a.windows:
        g = np.genfromtxt(a.run / "gauges.csv", delimiter=",", names=True) if (a.run / "gauges.csv").exists() else None
        period = 1.0 / a.freq
        k = 0
        while (k + a.cycles) * period <= min(a.t1, float(f["t"][-1])) + 1e-9:
            t0, t1 = k * period, (k + a.cycles) * period + 1e-9
            row = {"t0": round(t0, 4), "t1": round(t1, 4), "Fx": harmonics(f["t"], f["Fx"], a.freq, t0, t1)}
            for name in (g.dtype.names[1:] if g is not None else ()):
                row[name] = harmonics(g["t"], g[name], a.freq, t0, t1)
            print(json.dumps(row))
            k += 1
        return
    out = {"run": str(a.run), "freq": a.freq}
    out["Fx"] = harmonics(f["t"], f["Fx"], a.freq, a.t0, a.t1)
    if (a.run / "gauges.csv").exists():
        g = np.genfromtxt(a.run / "gauges.csv", delimiter=",", names=True)
        for name in g.dtype.names[1:]:
            out[name] = harmonics(g["t"], g[name], a.freq, a.t0, a.t1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
