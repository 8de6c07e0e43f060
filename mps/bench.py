"""``make bench``: particle-steps per second and PPE iterations of the CPU backend.

Cases (issue 2): cylinder_sway (3D) at l0 = 0.02 m and cylinder_sway_2d at l0 = 0.005 m, 1.2 Hz,
impulsive start, each timed over a fixed number of steps after a warm-up that compiles the
kernels; variants in the same run: 1 numba thread and all threads.  Prints a Markdown table
and the machine.  Usage: python -m mps.bench [--steps N] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numba
from sloshcase.provenance import machine_name

from .run import Simulation, resolve_config
from .step import advance

CASES = [("cylinder_sway", 0.02), ("cylinder_sway_2d", 0.005)]


cpu_name = machine_name  # one definition of the machine's name, shared with foam_cases (sloshcase)


def time_case(case: str, dx: float, steps: int, threads: int) -> dict:
    numba.set_num_threads(threads)
    cfg = resolve_config(case, [{"mps": {"dx": dx}, "motion": {"frequency": 1.2}, "time": {"output_interval": 0.0}}])
    sim = Simulation(cfg)
    for _ in range(5):  # warm-up: compile, first neighbour lists
        sim.t = advance(sim.backend, sim.state, cfg, sim.t).t
    iters = []
    t0 = time.perf_counter()
    for _ in range(steps):
        info = advance(sim.backend, sim.state, cfg, sim.t)
        sim.t = info.t
        iters.append(info.ppe_iters)
    wall = time.perf_counter() - t0
    n = sim.counts["total"]
    return {"case": case, "l0_m": dx, "particles": n, "fluid": sim.counts["fluid"], "threads": threads,
            "steps": steps, "wall_s": wall, "ms_per_step": 1e3 * wall / steps,
            "particle_steps_per_s": n * steps / wall, "ppe_iterations_mean": sum(iters) / len(iters)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--json", help="also write the rows to this file")
    a = ap.parse_args(argv)
    allt = numba.config.NUMBA_NUM_THREADS
    rows = [time_case(c, dx, a.steps, t) for c, dx in CASES for t in sorted({1, allt})]
    print(f"\nmachine: {cpu_name()}, {os.cpu_count()} logical CPUs, numba {numba.__version__}, "
          f"load average {os.getloadavg()[0]:.2f} at the end\n")
    print("| case | l0 (m) | particles | threads | ms/step | particle-steps/s | PPE iterations (mean) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['case']} | {r['l0_m']} | {r['particles']:,} | {r['threads']} | {r['ms_per_step']:.1f} | "
              f"{r['particle_steps_per_s']:.3g} | {r['ppe_iterations_mean']:.1f} |")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"machine": cpu_name(), "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
