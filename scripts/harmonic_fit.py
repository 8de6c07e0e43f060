"""First and second harmonics of a run's wave gauges and force at the forcing frequency (issue 11, session 11).

    python scripts/harmonic_fit.py RUN --freq 1.2 [--t0 4] [--t1 9.8]

Least-squares fit of a mean and the F and 2F harmonics over t0 to the last whole cycle before t1; the phase is
against x_tank = A sin(2 pi F t) (negative: lagging).  Reads RUN/gauges.csv (if present) and RUN/forces.csv, of either
solver (the shared run-folder schema).  Prints one JSON line.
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--freq", type=float, required=True, help="forcing frequency F [Hz]")
    ap.add_argument("--t0", type=float, default=4.0)
    ap.add_argument("--t1", type=float, default=9.8)
    a = ap.parse_args(argv)
    out = {"run": str(a.run), "freq": a.freq}
    f = np.genfromtxt(a.run / "forces.csv", delimiter=",", names=True)
    out["Fx"] = harmonics(f["t"], f["Fx"], a.freq, a.t0, a.t1)
    if (a.run / "gauges.csv").exists():
        g = np.genfromtxt(a.run / "gauges.csv", delimiter=",", names=True)
        for name in g.dtype.names[1:]:
            out[name] = harmonics(g["t"], g[name], a.freq, a.t0, a.t1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
