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
the run also leaves its run folder there (forces.csv, config.toml, ...), which ``scripts/force_noise.py`` reads.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mps import config as C
from mps.outputs import Writer
from mps.physics.kernels import FLUID, WALL
from mps.run import Simulation, resolve_config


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


class GapSampler(Writer):
    """A writer of the run loop: :func:`gap_sample` every ``every`` seconds from ``t0`` on, summed."""

    def __init__(self, t0: float, every: float, l0: float, side: float, zmin: float, zmax: float):
        self.next, self.every, self.l0, self.box = t0, every, l0, (side, zmin, zmax)
        self.candidates, self.dry, self.dist = 0, 0, []

    def due(self, number, t):
        return t >= self.next - 1e-9

    def write(self, sim, step):
        self.next += self.every
        st = sim.state
        c, d, ds = gap_sample(st.pos, st.ptype, st.surf, step.info.x_tank, self.l0, *self.box)
        self.candidates, self.dry = self.candidates + c, self.dry + d
        self.dist += ds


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
    ap.add_argument("--out", default=None, help="run folder to keep (forces.csv for force_noise.py)")
    a = ap.parse_args(argv)
    if not 0.0 <= a.t0 < a.t_end:
        ap.error(f"--t0 {a.t0}: needs 0 <= t0 < t_end = {a.t_end}")
    if a.every <= 0.0:
        ap.error(f"--every {a.every}: needs > 0")
    over = {"mps": {"dx": a.dx}, "time": {"t_end": a.t_end, "output_interval": 0.0}, "output": {"vtu": False}}
    if a.case == "cylinder_sway_2d":
        over["motion"] = {"frequency": a.freq}
    cfg = resolve_config(a.case, [over] + [C.parse_override(s) for s in a.set])
    run_dir = Path(a.out) if a.out else None
    if run_dir is not None:
        run_dir.mkdir(parents=True, exist_ok=True)
    gap = GapSampler(a.t0, a.every, a.dx, a.side, a.zmin, a.zmax)
    Simulation(cfg, "cpu").run(run_dir, progress=False, extra_writers=[gap])
    dd = np.array(gap.dist) if gap.dist else np.array([np.nan])
    out = {"dx": a.dx, "freq": a.freq, "set": a.set, "window": [a.t0, a.t_end], "candidates": gap.candidates,
           "dry_fraction": round(gap.dry / gap.candidates, 4) if gap.candidates else None,
           "nearest_fluid_mean_l0": round(float(np.mean(dd)), 3),
           "nearest_fluid_p90_l0": round(float(np.percentile(dd, 90)), 3)}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
