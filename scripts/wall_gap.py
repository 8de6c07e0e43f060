"""How often the liquid stands off a dry wall (issue 11, session 14): a 2D cylinder sway run with a gap statistic
of its side walls.

    .venv/bin/python scripts/wall_gap.py --dx 0.01 --freq 1.2 --t-end 10 --t0 4 [--set mps.scheme=...] [--out DIR]

Every ``--every`` seconds from ``--t0`` on, each wall particle of the side walls (|x - x_tank| > --side, z in
[--zmin, --zmax]) that has fluid within 2.5 l0, some of it more than l0/2 above the wall particle, is a candidate:
the liquid is beside it and higher, so a wall that follows the liquid would be wet there.  The statistic is the
fraction of candidates that are still dry (n < beta_wall n0, P = 0) and the distance from each candidate to its
nearest fluid particle (about 1 l0 on a wetted wall).  A force spike at 1.2 Hz is the rising liquid closing such a
gap at about 1 m/s (docs/accuracy-search.md, session 14).

Prints one JSON line (dry fraction, candidates, nearest-fluid distance mean / 90th percentile in l0); with ``--out``
also writes forces.csv (t, x_tank, Fx) and a config.toml there, which ``scripts/force_noise.py`` reads.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mps import config as C
from mps.run import Simulation, resolve_config

FLUID, WALL = 0, 1


def gap_sample(pos, ptype, surf, x_tank: float, l0: float, side: float = 0.12, zmin: float = -0.12,
               zmax: float = 0.2):
    """(candidates, dry, distances / l0) of one snapshot.  ``pos`` (N, 3), ``ptype`` 0 fluid / 1 wall / 2 dummy,
    ``surf`` 1 for a dry wall particle; the tank centre at x = ``x_tank``."""
    pos = np.asarray(pos, dtype=float)
    fluid = pos[np.asarray(ptype) == FLUID]
    walls = np.nonzero((np.asarray(ptype) == WALL) & (np.abs(pos[:, 0] - x_tank) > side)
                       & (pos[:, 2] > zmin) & (pos[:, 2] < zmax))[0]
    cand, dry, dist = 0, 0, []
    for w in walls:
        d = np.sqrt(((fluid - pos[w]) ** 2).sum(axis=1))
        near = d < 2.5 * l0
        if not np.any(near & (fluid[:, 2] > pos[w, 2] + 0.5 * l0)):
            continue
        cand += 1
        dist.append(float(d.min()) / l0)
        dry += int(surf[w] != 0)
    return cand, dry, dist


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--freq", type=float, default=1.2)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--t0", type=float, default=4.0, help="start of the statistic's window [s]")
    ap.add_argument("--every", type=float, default=0.005, help="seconds between snapshots")
    ap.add_argument("--side", type=float, default=0.12, help="side walls: |x - x_tank| above this [m]")
    ap.add_argument("--zmin", type=float, default=-0.12)
    ap.add_argument("--zmax", type=float, default=0.2)
    ap.add_argument("--case", default="cylinder_sway_2d")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out", default=None, help="folder for forces.csv and config.toml (force_noise.py)")
    a = ap.parse_args(argv)
    if not 0.0 <= a.t0 < a.t_end:
        ap.error(f"--t0 {a.t0}: needs 0 <= t0 < t_end = {a.t_end}")
    if a.every <= 0.0:
        ap.error(f"--every {a.every}: needs > 0")
    over = [{"mps": {"dx": a.dx}, "time": {"t_end": a.t_end, "output_interval": 0.0}}]
    if a.case == "cylinder_sway_2d":
        over[0]["motion"] = {"frequency": a.freq}
    cfg = resolve_config(a.case, over + [C.parse_override(s) for s in a.set])
    sim = Simulation(cfg, "cpu")
    st, it = sim.state, []
    ts, xs, fx = [], [], []
    nxt, cand, dry, dist = a.t0, 0, 0, []
    while sim.t < a.t_end - 1e-9:
        s = sim._step(it, a.t_end)
        xt = cfg.tank_motion.state(sim.t)[0]
        ts.append(sim.t)
        xs.append(xt)
        fx.append(float(s.force[0]))
        if sim.t >= nxt - 1e-9:
            nxt += a.every
            c, d, ds = gap_sample(st.pos, st.ptype, st.surf, xt, a.dx, a.side, a.zmin, a.zmax)
            cand, dry, dist = cand + c, dry + d, dist + ds
    dd = np.array(dist) if dist else np.array([np.nan])
    out = {"dx": a.dx, "freq": a.freq, "set": a.set, "window": [a.t0, a.t_end], "candidates": cand,
           "dry_fraction": round(dry / cand, 4) if cand else None,
           "nearest_fluid_mean_l0": round(float(np.mean(dd)), 3),
           "nearest_fluid_p90_l0": round(float(np.percentile(dd, 90)), 3)}
    if a.out:
        d = Path(a.out)
        d.mkdir(parents=True, exist_ok=True)
        np.savetxt(d / "forces.csv", np.c_[ts, xs, fx], delimiter=",", header="t,x_tank,Fx", comments="")
        (d / "config.toml").write_text(f"[motion]\nfrequency = {cfg.motion.frequency!r}\n")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
