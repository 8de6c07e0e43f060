"""``make bench``: particle-steps per second and PPE iterations of the CPU backend.

Cases (issue 2): cylinder_sway (3D) at l0 = 0.02 m and cylinder_sway_2d at l0 = 0.005 m, 1.2 Hz,
impulsive start, each timed over a fixed number of steps after a warm-up that compiles the
kernels; variants in the same run: 1 numba thread and all threads.  Prints a Markdown table
and the machine.  Usage: python -m mps.bench [--steps N] [--json FILE]

``--compare KEY=A,B`` (issue 12): time-to-solution of two (or more) variants of one configuration
key, run one after the other in this process on the issue's cases (``--cases``, presets of
:data:`PRESETS`: ``cyl2d`` the 2D cylinder at 10 mm, ``tank`` the Faltinsen et al. 2000 tank at
10 mm, ``cyl3d`` the 3D cylinder at 20 mm), each from t = 0 to ``--t-sim`` s of simulated time after
a warm-up run that compiles the kernels.  Prints, per case and variant, wall seconds per simulated
second (the loop; the particle build apart), steps, PPE iterations per step, particle-steps/s, the
machine and its load, and the ratio of each variant to the first.  E.g.

    python -m mps.bench --compare mps.ppe_solver=pcg_jacobi,amg --cases cyl2d,tank --t-sim 1
    python -m mps.bench --compare mps.dt_mode=fixed,adaptive --cases cyl2d --t-sim 10
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time

import numba
from sloshcase.provenance import machine_name

from .run import Simulation, resolve_config
from .step import advance

CASES = [("cylinder_sway", 0.02), ("cylinder_sway_2d", 0.005)]

#: the Faltinsen et al. 2000 tank of issue 12: 1.73 m x 1.15 m, water 0.6 m, A = 0.032 m, T = 1.3 s, l0 = 10 mm
TANK = ("box_sway", {"tank": {"width": 1.73, "height": 1.15, "fill": 0.6 / 1.15},
                     "motion": {"amplitude": 0.032, "frequency": 1.0 / 1.3}, "mps": {"dx": 0.01}})
#: the three cases of issue 12's table (--compare --cases)
PRESETS = {
    "cyl2d": ("cylinder_sway_2d", {"mps": {"dx": 0.01}, "motion": {"frequency": 1.2}}),
    "tank": TANK,
    "cyl3d": ("cylinder_sway", {"mps": {"dx": 0.02}, "motion": {"frequency": 1.2}}),
}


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
          "assemble_ppe", "solve_ppe", "finish_pressure", "correct", "shift", "tank_force")


def stage_profile(case: str, dx: float, steps: int, sets: list[str] = (), after: float = 0.0) -> dict:
    """Wall time per stage of mps.step.advance (each backend method timed around its call); ``sets``:
    SECTION.KEY=VALUE overrides (--set).  The run first steps to the simulated time ``after`` (at least 5
    steps), untimed, so that a late, sloshing state can be profiled; the steps go through the run's own
    loop (Simulation._step: the adaptive step's choice included, in "other")."""
    from .config import parse_override

    cfg = resolve_config(case, [{"mps": {"dx": dx}, "motion": {"frequency": 1.2}, "time": {"output_interval": 0.0}},
                                *map(parse_override, sets)])
    sim = Simulation(cfg)
    be = sim.backend
    far = math.inf  # no end of run: the adaptive step is never clipped
    iters = []
    while sim.step_no < 5 or sim.t < after:
        sim._step(iters, far)
    t_start, builds0 = sim.t, int(sim.state.n_builds)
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
    iters = []
    t0 = time.perf_counter()
    for _ in range(steps):
        sim._step(iters, far)
    wall = time.perf_counter() - t0
    return {"case": case, "l0_m": dx, "particles": sim.counts["total"], "steps": steps, "wall_s": wall,
            "t_start": t_start, "t_end": sim.t, "ppe_iterations_mean": sum(iters) / len(iters),
            "neighbour_builds": int(sim.state.n_builds) - builds0,
            "ms_per_step": {k: 1e3 * v / steps for k, v in spent.items()},
            "other_ms_per_step": 1e3 * (wall - sum(spent.values())) / steps}


def _warm_up(name: str, overs: list, cfg):
    """A few steps of the same variant on a coarser lattice (3 l0, or as coarse as the tank allows)."""
    from .config import ConfigError

    for f in (3.0, 2.0, 1.0):
        try:
            return resolve_config(name, [*overs, {"mps": {"dx": f * cfg.mps.dx}, "time": {"t_end": 3 * f * cfg.dt},
                                                  "initial": {"relax_iterations": 0}}])
        except ConfigError:
            if f == 1.0:
                raise


def compare(key: str, values: list[str], cases: list[str], t_sim: float, sets: list[str]) -> list[dict]:
    """Each case of ``cases`` with ``key`` set to each of ``values`` (plus ``sets``), 0 -> t_sim."""
    from .config import ConfigError, parse_override

    rows = []
    for case in cases:
        if case not in PRESETS:
            raise ConfigError(f"--cases {case!r}: unknown; valid: {', '.join(PRESETS)}")
        name, over = PRESETS[case]
        for v in values:
            overs = [over, {"time": {"t_end": t_sim, "output_interval": 0.0}}, *map(parse_override, sets),
                     parse_override(f"{key}={v}")]
            cfg = resolve_config(name, overs)
            Simulation(_warm_up(name, overs, cfg)).run(None, progress=False)  # compile / load this variant's kernels
            t0 = time.perf_counter()
            sim = Simulation(cfg)
            build = time.perf_counter() - t0
            s = sim.run(None, progress=False).summary
            rows.append({"case": case, "name": name, "variant": f"{key}={v}", "particles": s["particles"]["total"],
                         "build_s": build, "wall_s": s["wall_time_s"], "t_sim_s": s["t_reached_s"], "steps": s["steps"],
                         "wall_per_sim_s": s["wall_time_s"] / s["t_reached_s"],
                         "ppe_iterations_mean": s["ppe_iterations_mean"],
                         "particle_steps_per_s": s["particle_steps_per_s"], "load_after": os.getloadavg()[0]})
    return rows


def print_compare(rows: list[dict], load0: float) -> None:
    print(f"\nmachine: {cpu_name()}, {os.cpu_count()} logical CPUs, numba {numba.__version__}, numba threads "
          f"{numba.get_num_threads()}, load average {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end\n")
    print("| case | variant | particles | simulated s | steps | wall s per simulated s | ratio | PPE it/step | "
          "particle-steps/s | build s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    first = {}
    for r in rows:
        base = first.setdefault(r["case"], r)
        print(f"| {r['case']} ({r['name']}) | {r['variant']} | {r['particles']:,} | {r['t_sim_s']:.3g} | {r['steps']} | "
              f"{r['wall_per_sim_s']:.2f} | {r['wall_per_sim_s'] / base['wall_per_sim_s']:.3f} | "
              f"{r['ppe_iterations_mean']:.1f} | {r['particle_steps_per_s']:.3g} | {r['build_s']:.1f} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--compare", metavar="KEY=A,B", help="time-to-solution of variants of one key, e.g. mps.ppe_solver=pcg_jacobi,amg")
    ap.add_argument("--cases", default="cyl2d", help=f"--compare: comma-separated presets ({', '.join(PRESETS)})")
    ap.add_argument("--t-sim", type=float, default=1.0, help="--compare: simulated seconds per run")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="--compare: for every variant; --stages: for the profiled run")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--stages", metavar="CASE:DX", help="instead: time per stage of one case, e.g. cylinder_sway_2d:0.01")
    ap.add_argument("--after", type=float, default=0.0, metavar="T",
                    help="--stages: step to simulated time T [s] first (untimed), to profile a late state")
    a = ap.parse_args(argv)
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
    if a.compare:
        key, _, vals = a.compare.partition("=")
        values = [v for v in vals.split(",") if v]
        if not key or len(values) < 2:
            ap.error(f"--compare {a.compare!r}: expected KEY=A,B (two or more values)")
        load0 = os.getloadavg()[0]
        rows = compare(key, values, [c for c in a.cases.split(",") if c], a.t_sim, a.set)
        print_compare(rows, load0)
        if a.json:
            with open(a.json, "w") as fh:
                json.dump({"machine": cpu_name(), "load_start": load0, "rows": rows}, fh, indent=2)
        return
    if a.stages:
        case, dx = a.stages.split(":")
        r = stage_profile(case, float(dx), a.steps, a.set, a.after)
        print(f"\nmachine: {cpu_name()}, numba threads {numba.get_num_threads()}, load average "
              f"{os.getloadavg()[0]:.2f}; {r['case']} l0 = {r['l0_m']} m, {r['particles']:,} particles, {r['steps']} steps "
              f"from t = {r['t_start']:.4g} s to {r['t_end']:.4g} s, {r['ppe_iterations_mean']:.1f} PPE iterations per step, "
              f"{r['neighbour_builds']} neighbour-list builds\n")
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
