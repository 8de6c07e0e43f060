"""``make bench-ppe``: PPE solvers side by side on the same matrices (issue 12, item 2).

A run of a case is advanced to a time where the tank moves, then the pressure system of the next
steps (matrix A = -<lap>, right-hand side b, the warm start from the last pressure) is taken from
the CPU backend and solved by each candidate, in one process on the same machine:

* ``jacobi-pcg``: the project's solver (``cpu_kernels.pcg``, numba), warm start: what runs today;
* ``jacobi-pcg-cold``: the same from x = 0 (what the warm start is worth);
* ``amg-cg``: scipy's CG preconditioned by PyAMG's own ``aspreconditioner`` V-cycle (smoothed
  aggregation), the set-up shown apart; both with OpenBLAS held to one thread (unlimited, its
  threads spin against numba's and the set-up took 2.1 s instead of 0.13 s under load);
* ``splu``: a sparse direct solve (SuperLU, 2D sizes), the factorisation shown apart;
* ``ssor-pcg``: what ``mps.ppe_solver = "pcg_ssor"`` runs (``cpu_kernels.pcg_ssor``, Eisenstat's form);
* ``jacobi-pcg, upper triangle``: what ``mps.ppe_solver = "pcg_sym"`` runs (``cpu_kernels.pcg_sym``), the
  triangle's extraction shown as its set-up;
* ``ilu-cg``: CG with an incomplete-LU preconditioner (scipy ``spilu``, drop tolerance 1e-4);
* ``amg (mps, fresh)``: what ``mps.ppe_solver = "amg"`` runs (``cpu_kernels.pcg_preconditioned`` with
  the CPU backend's V-cycle), the hierarchy set up on each system;
* ``amg (mps, reused)``: the same with one hierarchy, set up on the first captured system, for all
  of them (the first solve is left out of the mean: ages 1 .. steps - 1).

Then (``--loop N``, default 20) the time loop itself: from the state at t0, N steps with each
``mps.ppe_solver`` variant (``pcg_jacobi``, ``amg`` with ``mps.amg_reuse`` = 1, 5, 10, 20, ``pcg_ssor``, ``pcg_sym``): ms per
step and per solve (set-ups included), iterations, the solver's residual and the largest
difference of Fx from the Jacobi-PCG steps relative to the largest |Fx| (the load's sensitivity
to the solver).

Every solve stops at the run's relative residual ``mps.ppe_rtol``; the table gives iterations,
wall time, the true relative residual |b - A x| / |b| and the largest pressure difference from the
direct solution relative to the largest pressure (what a solver's stopping point does to the
load).  Usage: python -m mps.bench_ppe [--case cylinder|tank] [--steps N] [--t0 T] [--loop N] [--json F]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from .backends import cpu_kernels as K
from .backends.base import PPE_SOLVERS
from .backends.cpu import CPUBackend
from .bench import TANK, cpu_name
from .run import Simulation, resolve_config
from .step import advance

CASES = {
    # the issue-12 table: the 2D cylinder at 10 mm and the Faltinsen et al. 2000 tank at 10 mm
    "cylinder": ("cylinder_sway_2d", {"mps": {"dx": 0.01}, "motion": {"frequency": 1.2}}),
    "tank": TANK,
}


def capture(case: str, t0: float, steps: int, over: dict | None = None):
    """Advance ``case`` to t0, then return the PPE systems of the next ``steps`` steps (``over``:
    more overrides, e.g. another spacing)."""
    name, base = CASES[case]
    cfg = resolve_config(name, [base, over or {}, {"time": {"output_interval": 0.0}}])
    sim = Simulation(cfg)
    be, st = sim.backend, sim.state
    while sim.t < t0:
        sim.t = advance(be, st, cfg, sim.t).t
    systems = []
    orig = be.solve_ppe

    def grab(s):
        x0 = s.p.astype(np.float64)
        x0[s.diag == 1.0] = 0.0
        systems.append((s.diag.astype(np.float64), s.vals.astype(np.float64), s.ptr.copy(), s.idx.copy(),
                        s.rhs.astype(np.float64), x0))
        return orig(s)

    be.solve_ppe = grab
    for _ in range(steps):
        sim.t = advance(be, st, cfg, sim.t).t
    be.solve_ppe = orig
    return sim, systems


def to_csr(diag, vals, ptr, idx):
    import scipy.sparse as sp

    n = diag.shape[0]
    rows = np.repeat(np.arange(n), np.diff(ptr))
    A = sp.csr_matrix((vals, (rows, idx)), shape=(n, n)) + sp.diags(diag)
    A.eliminate_zeros()
    return A.tocsr()


def _cg(A, b, x0, rtol, M=None, maxiter=5000):
    """scipy CG with the project's stopping rule (|r| <= rtol |b|); returns x and the iterations."""
    from scipy.sparse.linalg import cg

    it = [0]

    def cb(_):
        it[0] += 1

    x, info = cg(A, b, x0=x0, rtol=rtol, atol=0.0, maxiter=maxiter, M=M, callback=cb)
    return x, it[0]


class _Setup:
    """Holder of an AMG set-up (the attributes CPUBackend._amg_setup writes)."""
    amg = amg_source = None
    amg_age = 0


def loop_variants(sim, steps: int, variants) -> list[dict]:
    """From sim's current state, ``steps`` steps of the time loop with each (name, ppe_solver,
    amg_reuse) variant on a copy of the state; times per step and per solve, forces."""
    import copy
    import dataclasses

    be, cfg = sim.backend, sim.cfg
    rows = []
    for name, solver, reuse, rtol in variants:
        st = copy.deepcopy(sim.state)
        st.amg = st.amg_source = None
        st.amg_age = 0
        be.set_params(st, dataclasses.replace(st.prm, ppe_solver=PPE_SOLVERS[solver], amg_reuse=reuse,
                                              ppe_rtol=rtol or st.prm.ppe_rtol))
        solve = [0.0]
        orig = be.solve_ppe

        def timed(s, orig=orig):
            t = time.perf_counter()
            r = orig(s)
            solve[0] += time.perf_counter() - t
            return r

        be.solve_ppe = timed
        t, its, res, fx = sim.t, [], [], []
        t0 = time.perf_counter()
        try:
            for _ in range(steps):
                info = advance(be, st, cfg, t)
                t = info.t
                its.append(info.ppe_iters)
                res.append(info.ppe_residual)
                fx.append(float(info.force[0]))
        finally:
            be.solve_ppe = orig
        wall = time.perf_counter() - t0
        rows.append({"variant": name, "ms_per_step": 1e3 * wall / steps, "solve_ms": 1e3 * solve[0] / steps,
                     "iterations": float(np.mean(its)), "iterations_max": int(max(its)),
                     "residual_max": float(max(res)), "fx": fx})
    ref = np.asarray(rows[0]["fx"])
    scale = float(np.max(np.abs(ref))) or 1.0
    for r in rows:
        r["dfx_rel"] = float(np.max(np.abs(np.asarray(r.pop("fx")) - ref))) / scale
    return rows


#: (name, mps.ppe_solver, mps.amg_reuse, mps.ppe_rtol or None = the run's); the second row is the
#: reference for the force column: Jacobi-PCG itself, stopped 100 x tighter
LOOP_VARIANTS = [("pcg_jacobi", "pcg_jacobi", 1, None), ("pcg_jacobi, ppe_rtol 1e-10", "pcg_jacobi", 1, 1e-10),
                 ("amg, amg_reuse 1", "amg", 1, None), ("amg, amg_reuse 5", "amg", 5, None),
                 ("amg, amg_reuse 10", "amg", 10, None), ("amg, amg_reuse 20", "amg", 20, None),
                 ("pcg_ssor", "pcg_ssor", 1, None), ("pcg_sym", "pcg_sym", 1, None)]
#: mps.ssor_omega of the captured-system rows (the config's default)
SSOR_OMEGA = 1.5


def _upper_triangle(vals, ptr, idx):
    """(uptr, uidx, uval) of ``cpu_kernels.upper_triangle``, in arrays of its own."""
    u = (np.empty(ptr.shape[0], np.int64), np.empty(vals.shape[0], idx.dtype), np.empty(vals.shape[0]))
    K.upper_triangle(vals, ptr, idx, *u)
    return u


def solve_all(system, rtol: float, reused=None) -> list[dict]:
    import scipy.sparse.linalg as spla

    diag, vals, ptr, idx, b, x0 = system
    A = to_csr(diag, vals, ptr, idx)
    bn = float(np.linalg.norm(b))
    rows = []

    t = time.perf_counter()
    lu = spla.splu(A.tocsc())
    t_fact = time.perf_counter() - t
    t = time.perf_counter()
    x_ref = lu.solve(b)
    t_sol = time.perf_counter() - t
    pscale = float(np.max(np.abs(x_ref))) or 1.0

    def row(name, x, iters, wall, setup=0.0):
        rows.append({"solver": name, "iterations": int(iters), "solve_s": wall, "setup_s": setup,
                     "residual": float(np.linalg.norm(b - A @ x)) / bn,
                     "dp_rel": float(np.max(np.abs(x - x_ref))) / pscale})

    row("splu", x_ref, 1, t_sol, t_fact)
    for name, start in (("jacobi-pcg", x0), ("jacobi-pcg-cold", np.zeros_like(x0))):
        x = start.copy()
        t = time.perf_counter()
        it, _ = K.pcg(diag, vals, ptr, idx, b, x, rtol, 100000)
        row(name, x, it, time.perf_counter() - t)
    x = x0.copy()
    t = time.perf_counter()
    it, _ = K.pcg_ssor(diag, vals, ptr, idx, b, x, rtol, 100000, SSOR_OMEGA)
    row(f"ssor-pcg (omega {SSOR_OMEGA})", x, it, time.perf_counter() - t)
    t = time.perf_counter()
    u = _upper_triangle(vals, ptr, idx)
    t_setup = time.perf_counter() - t
    x = x0.copy()
    t = time.perf_counter()
    it, _ = K.pcg_sym(diag, *u, b, x, rtol, 100000)
    row("jacobi-pcg, upper triangle (pcg_sym)", x, it, time.perf_counter() - t, t_setup)
    try:
        import pyamg

        from .backends.cpu import _one_blas_thread

        with _one_blas_thread():
            t = time.perf_counter()
            ml = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric")
            M = ml.aspreconditioner(cycle="V")
            t_setup = time.perf_counter() - t
            t = time.perf_counter()
            x, it = _cg(A, b, x0.copy(), rtol, M=M)
            row("amg-cg", x, it, time.perf_counter() - t, t_setup)
    except ImportError:
        pass
    st = _Setup()
    t = time.perf_counter()
    CPUBackend._amg_setup(st, diag, vals, ptr, idx)
    t_setup = time.perf_counter() - t
    x = x0.copy()
    t = time.perf_counter()
    it, _ = K.pcg_preconditioned(diag, vals, ptr, idx, b, x, rtol, 100000, st.amg)
    row("amg (mps, fresh)", x, it, time.perf_counter() - t, t_setup)
    if reused is not None:
        x = x0.copy()
        t = time.perf_counter()
        it, _ = K.pcg_preconditioned(diag, vals, ptr, idx, b, x, rtol, 100000, reused.amg)
        row("amg (mps, reused)", x, it, time.perf_counter() - t)
    t = time.perf_counter()
    ilu = spla.spilu(A.tocsc(), drop_tol=1e-4, fill_factor=10)
    M = spla.LinearOperator(A.shape, ilu.solve)
    t_setup = time.perf_counter() - t
    t = time.perf_counter()
    x, it = _cg(A, b, x0.copy(), rtol, M=M)
    row("ilu-cg", x, it, time.perf_counter() - t, t_setup)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES), default="cylinder")
    ap.add_argument("--t0", type=float, default=0.5, help="simulated time before the systems are taken [s]")
    ap.add_argument("--steps", type=int, default=3, help="number of consecutive systems solved")
    ap.add_argument("--loop", type=int, default=20, help="time-loop steps per mps.ppe_solver variant (0 = none)")
    ap.add_argument("--json", help="also write the rows to this file")
    a = ap.parse_args(argv)
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
    sim, systems = capture(a.case, a.t0, a.steps)
    rtol = sim.cfg.mps.ppe_rtol
    K.pcg(*systems[0][:5], systems[0][5].copy(), rtol, 10)  # compile before timing
    K.pcg_ssor(*systems[0][:5], systems[0][5].copy(), rtol, 10, SSOR_OMEGA)
    K.pcg_sym(systems[0][0], *_upper_triangle(*systems[0][1:4]), systems[0][4], systems[0][5].copy(), rtol, 10)
    reused = _Setup()
    CPUBackend._amg_setup(reused, *systems[0][:4])
    per = {}
    for k, s in enumerate(systems):
        for r in solve_all(s, rtol, reused if k > 0 else None):
            per.setdefault(r["solver"], []).append(r)
    n = systems[0][0].shape[0]
    unknowns = int(np.count_nonzero(systems[0][0] != 1.0))
    import numba

    print(f"\nmachine: {cpu_name()}, {os.cpu_count()} logical CPUs, numba threads {numba.get_num_threads()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"case {a.case} ({CASES[a.case][0]}), {n} particles, {unknowns} unknowns, "
          f"{int(systems[0][2][-1])} pairs, systems at t = {a.t0:g} s + {a.steps} steps, rtol {rtol:g}\n")
    print("| solver | iterations | solve ms | set-up ms | true residual | max dp / max p |")
    print("|---|---:|---:|---:|---:|---:|")
    out = []
    for name, rs in per.items():
        m = {k: float(np.mean([r[k] for r in rs])) for k in ("iterations", "solve_s", "setup_s", "residual", "dp_rel")}
        out.append({"solver": name, **m})
        print(f"| {name} | {m['iterations']:.0f} | {1e3 * m['solve_s']:.2f} | {1e3 * m['setup_s']:.2f} | "
              f"{m['residual']:.1e} | {m['dp_rel']:.1e} |")
    loop = []
    if a.loop > 0:
        loop = loop_variants(sim, a.loop, LOOP_VARIANTS)
        print(f"\ntime loop from t = {sim.t:.4g} s, {a.loop} steps per variant, load average {os.getloadavg()[0]:.2f}\n")
        print("| mps.ppe_solver | ms/step | solve ms/step (set-ups in) | iterations (mean, max) | max residual | "
              "max dFx / max Fx vs the first row |")
        print("|---|---:|---:|---:|---:|---:|")
        for r in loop:
            print(f"| {r['variant']} | {r['ms_per_step']:.2f} | {r['solve_ms']:.2f} | {r['iterations']:.1f}, "
                  f"{r['iterations_max']} | {r['residual_max']:.1e} | {r['dfx_rel']:.1e} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"case": a.case, "particles": n, "unknowns": unknowns, "rtol": rtol, "rows": out,
                       "loop": loop, "machine": cpu_name()}, f, indent=1)


if __name__ == "__main__":
    main()
