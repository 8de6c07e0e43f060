"""Issue 13 parts 1-2, measured: motion-table interpolation error, wave gauges at rest and under sway
on both solvers (the numbers of BENCHMARKS.md, "Motion tables and wave gauges").

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/motion_gauges_check.py --out runs/motion_gauges

About two minutes on one core (2D, MPS l0 = 0.02 and 0.01 m, OpenFOAM 10 mm cells, 0.5-1 s each).
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from foam_cases import config as fconfig
from foam_cases import runner
from mps.run import resolve_config, run_case
from sloshcase import motion as sm

GAUGES = [[0.0], [0.15], [-0.15]]


def spline_errors():
    A, f = 0.015, 1.2
    w = 2 * math.pi * f
    print("table of A sin(2 pi f t), A = 15 mm, f = 1.2 Hz, 0-2 s: max |error| of x [m], v [m/s], a [m/s^2]")
    for h in (0.005, 0.01, 0.02):
        t = np.arange(0.0, 2.0 + 1e-9, h)
        tab, ref = sm.TableMotion(list(t), list(A * np.sin(w * t))), sm.SineMotion(A, f)
        tt = np.linspace(0.0, 2.0, 4001)
        e = np.abs(np.array([np.subtract(tab.state(x), ref.state(x)) for x in tt]))
        inner = (tt > 4 * h) & (tt < 2.0 - 4 * h)
        print(f"  h = {h * 1000:g} ms: all {e.max(0)}, inside (4 rows from the ends) {e[inner].max(0)}")


def mps_rest(out: Path):
    for dx in (0.02, 0.01):
        cfg = resolve_config("hydrostatic_cylinder", [{"mps": {"dx": dx}, "time": {"t_end": 0.5, "output_interval": 0.0},
                                                       "output": {"gauges": GAUGES, "vtu": False}}])
        t0 = time.time()
        res = run_case(cfg, out / f"mps_rest_{dx}", progress=False)
        g = np.loadtxt(res.run_dir / "gauges.csv", delimiter=",", skiprows=1)
        print(f"MPS at rest, l0 = {dx} m, 0.5 s ({time.time() - t0:.0f} s wall): max |z| per gauge {np.abs(g[:, 1:]).max(0)} m"
              f" ({np.abs(g[:, 1:]).max() / dx:.2f} l0), mean {g[:, 1:].mean(0)} m")


def foam(out: Path):
    res = {}
    for name, d in (("rest", {"case": "hydrostatic_cylinder_2d", "time": {"t_end": 1.0}}),
                    ("sway", {"case": "cylinder_sway_2d", "time": {"t_end": 0.6, "output_interval": 0.6}})):
        cfg = fconfig.from_dict({**d, "foam": {"vtk": False}, "output": {"gauges": GAUGES}})
        t0 = time.time()
        runner.run(cfg, out / f"foam_{name}", argv=["motion_gauges_check"], log=lambda *_: None, smoke=False)
        g = np.loadtxt(out / f"foam_{name}" / "gauges.csv", delimiter=",", skiprows=1)
        res[name] = g
        c, r, l_ = g[:, 1], g[:, 2], g[:, 3]
        sw = np.abs(r - l_).max()
        print(f"OpenFOAM {name} (10 mm cells, {time.time() - t0:.0f} s wall): max |z| {np.abs(g[:, 1:]).max(0)} m"
              + (f"; swing max|z(0.15) - z(-0.15)| {sw:.4f} m, max|z(0.15) + z(-0.15)| {np.abs(r + l_).max() / sw:.3f} swing,"
                 f" max|z(0)| {np.abs(c).max() / sw:.3f} swing" if sw > 0 else ""))
    return res["sway"]


def mps_sway(out: Path, vof: np.ndarray):
    for dx in (0.02, 0.01):
        cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": dx}, "time": {"t_end": 0.6, "output_interval": 0.0},
                                                   "output": {"gauges": GAUGES, "vtu": False}}])
        t0 = time.time()
        res = run_case(cfg, out / f"mps_sway_{dx}", progress=False)
        g = np.loadtxt(res.run_dir / "gauges.csv", delimiter=",", skiprows=1)
        rms = [float(np.sqrt(np.mean((g[:, k] - np.interp(g[:, 0], vof[:, 0], vof[:, k])) ** 2))) for k in (1, 2, 3)]
        print(f"MPS sway 1.2 Hz impulsive, l0 = {dx} m, 0.6 s ({time.time() - t0:.0f} s wall): rms(MPS - VOF) per gauge "
              f"{np.round(rms, 4)} m; max |z| MPS {np.abs(g[:, 1:]).max(0)}, VOF {np.abs(vof[:, 1:]).max(0)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="a new folder for the runs")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=False)
    spline_errors()
    mps_rest(out)
    vof = foam(out)
    mps_sway(out, vof)


if __name__ == "__main__":
    main()
