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


STAGES = ("move_walls", "ensure_neighbours", "predict", "collide", "move_fluid", "density_and_surface",
          "assemble_ppe", "solve_ppe", "finish_pressure", "correct", "tank_force")


def stage_profile(case: str, dx: float, steps: int) -> dict:
    """Wall time per stage of mps.step.advance (each backend method timed around its call)."""
    cfg = resolve_config(case, [{"mps": {"dx": dx}, "motion": {"frequency": 1.2}, "time": {"output_interval": 0.0}}])
    sim = Simulation(cfg)
    be = sim.backend
    for _ in range(5):
        sim.t = advance(be, sim.state, cfg, sim.t).t
    spent = {k: 0.0 for k in STAGES}

    def timed(name, f):
        def g(*a, **kw):
            t = time.perf_counter()
            r = f(*a, **kw)
            spent[name] += time.perf_counter() - t
            return r
        return g

    for k in STAGES:
        setattr(be, k, timed(k, getattr(be, k)))
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.t = advance(be, sim.state, cfg, sim.t).t
    wall = time.perf_counter() - t0
    return {"case": case, "l0_m": dx, "particles": sim.counts["total"], "steps": steps, "wall_s": wall,
            "ms_per_step": {k: 1e3 * v / steps for k, v in spent.items()},
            "other_ms_per_step": 1e3 * (wall - sum(spent.values())) / steps}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--stages", metavar="CASE:DX", help="instead: time per stage of one case, e.g. cylinder_sway_2d:0.01")
    a = ap.parse_args(argv)
    if a.stages:
        case, dx = a.stages.split(":")
        r = stage_profile(case, float(dx), a.steps)
        print(f"\nmachine: {cpu_name()}, numba threads {numba.get_num_threads()}, load average "
              f"{os.getloadavg()[0]:.2f}; {r['case']} l0 = {r['l0_m']} m, {r['particles']:,} particles, {r['steps']} steps\n")
        print("| stage | ms/step | share |")
        print("|---|---:|---:|")
        tot = sum(r["ms_per_step"].values()) + r["other_ms_per_step"]
        for k, v in list(r["ms_per_step"].items()) + [("(python, rest of the step)", r["other_ms_per_step"])]:
            print(f"| {k} | {v:.3f} | {100 * v / tot:.0f} % |")
        if a.json:
            with open(a.json, "w") as fh:
                json.dump(r, fh, indent=2)
        return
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
