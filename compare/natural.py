"""Natural sloshing frequency and damping of each run: ``python -m compare free-decay --runs ...``.

A free-decay run sways the tank, stops it at a crest (``motion.stop_time``, see
``sloshcase.motion.stop_instant``) and records the liquid's free oscillation.  Its frequency is
the cleanest single number to compare a solver with linear theory: no forcing, no resonance, no
start-up transient.  The window starts half a theory period after the stop (the stop's own
transient) and runs to the end of the record.
"""
from __future__ import annotations

import json
import math
import sys
from functools import lru_cache

from sloshcase.motion import stop_instant

from . import metrics, theory as th
from .runs import Run, find_runs, load_run
from .config import ConfigError


@lru_cache(maxsize=8)
def theory_frequency(radius: float, fill: float, g: float) -> float:
    """f_1 [Hz] of the linear theory (converged P2 finite elements)."""
    m = th.cylinder_theory(radius, fill, 2, g=g).modes
    return math.sqrt(m.kappa[0] * m.g) / (2 * math.pi)


def box_frequency(width: float, depth: float, g: float, n: int = 1) -> float:
    """f_n [Hz] of the rectangular tank, linear potential flow: omega_n^2 = g k_n tanh(k_n h), k_n = n pi / width
    (SPEC section 5; width 1 m, depth 0.3 m: f_1 = 0.7582 Hz)."""
    k = n * math.pi / width
    return math.sqrt(g * k * math.tanh(k * depth)) / (2 * math.pi)


def analyse(run: Run, skip_periods: float = 0.5) -> dict:
    """free_decay of the run's Fx after the stop, with the theory's f_1 and the deviation from it."""
    case = run.case
    stop = case.motion.stop_time
    if stop <= 0:
        raise ConfigError(f"{run.path}: motion.stop_time is 0, not a free-decay run")
    if case.tank.shape != "cylinder":
        raise ConfigError(f"{run.path}: free-decay theory is for the cylinder only")
    f1 = theory_frequency(case.tank.radius, case.tank.fill, case.fluid.g)
    ts = stop_instant(stop, run.frequency, run.ramp_time)
    r = metrics.free_decay(run.t, run.fx, ts + skip_periods / f1, f1)
    return {"run": str(run.path), "solver": run.label, "dim": run.dim, "resolution_m": run.resolution,
            "stop_instant_s": ts, "theory_f1_Hz": f1, "frequency_Hz": r.frequency,
            "deviation": r.frequency / f1 - 1.0, "crossings_Hz": r.crossings, "early_Hz": r.early, "damping_ratio": r.damping_ratio,
            "amplitude_N": r.amplitude, "cycles": r.cycles, "window_s": [r.t0, r.t1]}


def main(args) -> int:
    runs = []
    for p in args.runs:
        found = find_runs(p)
        runs += found or [load_run(p)]
    rows, skipped = [], []
    for r in runs:
        if r.case.motion.stop_time <= 0:
            continue
        try:
            rows.append(analyse(r))
        except ValueError as e:  # a run that stopped early: say so, go on with the others
            skipped.append(f"{r.path}: {e} (status {r.summary.get('status', '?')})")
    for line in skipped:
        print(f"skipped {line}", file=sys.stderr)
    if not rows:
        raise ConfigError("no analysable free-decay run (motion.stop_time > 0) among --runs")
    rows.sort(key=lambda d: (d["solver"], -(d["resolution_m"] or 0)))
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"linear theory f1 = {rows[0]['theory_f1_Hz']:.5f} Hz (R, fill of the first run)")
    print(f"{'solver':9s} {'res mm':>7s} {'f [Hz]':>9s} {'vs theory':>9s} {'crossings':>9s} {'early':>7s} "
          f"{'vs theory':>9s} {'zeta':>7s} {'amp [N]':>8s} {'cycles':>6s}  run")
    for d in rows:
        res = f"{d['resolution_m'] * 1000:g}" if d["resolution_m"] else "?"
        cr = f"{d['crossings_Hz']:.4f}" if d["crossings_Hz"] else "-"
        ea = (f"{d['early_Hz']:7.4f} {100 * (d['early_Hz'] / d['theory_f1_Hz'] - 1):+8.2f}%" if d["early_Hz"]
              else f"{'-':>7s} {'-':>9s}")
        print(f"{d['solver']:9s} {res:>7s} {d['frequency_Hz']:9.4f} {100 * d['deviation']:+8.2f}% {cr:>9s} {ea} "
              f"{d['damping_ratio']:7.4f} {d['amplitude_N']:8.1f} {d['cycles']:6.1f}  {d['run']}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("free-decay", help="natural frequency and damping of free-decay runs (motion.stop_time)",
                       description=__doc__)
    p.add_argument("--runs", nargs="+", required=True, help="run folders, or folders holding run folders")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=main)
