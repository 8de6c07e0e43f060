"""``make bench-gpu``: speed of the CUDA backend, split by stage, with CPU figures from the same run.

Cases (issue 3): cylinder_sway (3D, the paper's tank) at l0 = 0.02, 0.015 and 0.01 m, 1.2 Hz,
impulsive start.  For each: particle-steps per second and milliseconds per step by stage
(neighbour search, explicit part, density + surface, PPE assembly, PPE solve with its iteration
count, correction, force reduction), the time of one snapshot (output), an estimate of the bytes
the PPE solve moves per step against the card's bandwidth, and the change of the force history
in float32.  The CPU backend (all numba threads) runs the same cases for the ratio.

The per-stage split synchronises the device after every stage (a few microseconds each); the
particle-steps per second figure is measured separately, without those synchronisations.

Needs a real NVIDIA GPU: under the simulator or without a device it stops with the reason.
Usage: python -m mps.bench_gpu [--steps N] [--cpu-steps N] [--l0 0.02,0.015,0.01] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
from sloshcase.provenance import machine_name
import sys
import time
from collections import defaultdict

import numpy as np

GROUPS = {  # stage -> column of the table (issue 3's split)
    "ensure_neighbours": "neighbours", "move_walls": "explicit", "predict": "explicit",
    "collide": "explicit", "move_fluid": "explicit", "density_and_surface": "density+surface",
    "assemble_ppe": "ppe_assembly", "solve_ppe": "ppe_solve", "finish_pressure": "correction",
    "correct": "correction", "tank_force": "force",
}
COLUMNS = ["neighbours", "explicit", "density+surface", "ppe_assembly", "ppe_solve", "correction", "force"]


class StageTimer:
    """Backend proxy timing each stage (device synchronised after it)."""

    def __init__(self, backend, sync):
        self.b, self.sync, self.t = backend, sync, defaultdict(float)

    def __getattr__(self, name):
        f = getattr(self.b, name)
        if name not in GROUPS:
            return f

        def stage(*a, **k):
            t0 = time.perf_counter()
            out = f(*a, **k)
            self.sync()
            self.t[GROUPS[name]] += time.perf_counter() - t0
            return out

        return stage


def _config(l0: float, dtype: str):
    from .run import resolve_config

    return resolve_config("cylinder_sway", [{"mps": {"dx": l0, "dtype": dtype}, "motion": {"frequency": 1.2},
                                             "time": {"output_interval": 0.0}, "output": {"progress": False}}])


def time_backend(backend: str, l0: float, steps: int, dtype: str = "float64", warmup: int = 3,
                 split: bool = True) -> dict:
    from .run import Simulation
    from .step import advance

    cfg = _config(l0, dtype)
    sim = Simulation(cfg, backend)
    sync = (lambda: sim.backend.cuda.synchronize()) if backend == "cuda" else (lambda: None)
    for _ in range(warmup):  # compile, first lists
        sim.t = advance(sim.backend, sim.state, cfg, sim.t).t
    sync()
    forces, iters = [], []
    t0 = time.perf_counter()
    for _ in range(steps):
        info = advance(sim.backend, sim.state, cfg, sim.t)
        sim.t = info.t
        forces.append(info.force * sim.scale)
        iters.append(info.ppe_iters)
    sync()
    wall = time.perf_counter() - t0
    n = sim.counts["total"]
    row = {"backend": backend, "dtype": dtype, "l0_m": l0, "particles": n, "fluid": sim.counts["fluid"],
           "steps": steps, "wall_s": wall, "ms_per_step": 1e3 * wall / steps,
           "particle_steps_per_s": n * steps / wall, "ppe_iterations_mean": float(np.mean(iters)),
           "neighbour_builds": int(sim.state.n_builds), "forces": np.asarray(forces).tolist()}
    if split:
        timer = StageTimer(sim.backend, sync)
        ksplit = max(1, min(steps, 20))
        for _ in range(ksplit):
            sim.t = advance(timer, sim.state, cfg, sim.t).t
        row["ms_by_stage"] = {c: 1e3 * timer.t[c] / ksplit for c in COLUMNS}
        t1 = time.perf_counter()
        sim.backend.snapshot(sim.state)
        row["ms_snapshot"] = 1e3 * (time.perf_counter() - t1)
    if backend == "cuda":
        st = sim.state
        f = np.dtype(dtype).itemsize
        it = row["ppe_iterations_mean"]
        # per PCG iteration: matvec reads vals + idx + the gathered x (8 B, upper bound) per pair and
        # ptr, diag, p, q per row; the two vector kernels read/write ~9 float64 vectors
        per_it = st.nnz * (f + 4 + 8) + n * (4 + f + 8 + 8) + n * 9 * 8
        row["ppe_solve_bytes_per_step"] = per_it * it
        row["pairs"] = int(st.nnz)
    return row


def gpu_info() -> dict:
    from .backends.cuda import info

    i = info()
    if i.get("simulator"):
        raise SystemExit("bench-gpu: NUMBA_ENABLE_CUDASIM=1 is set; the simulator is not a GPU (unset it)")
    if not i.get("available"):
        raise SystemExit(f"bench-gpu needs an NVIDIA GPU with a working driver: {i.get('reason')}")
    return i


# rough peak memory bandwidth by card name (GB/s), for the bytes-moved note
BANDWIDTH = {"H100 SXM": 3350, "H100 PCIe": 2000, "H100": 3350, "H200": 4800, "A100": 2039, "L40S": 864,
             "RTX 4090": 1008}


def bandwidth(name: str) -> float | None:
    for k, v in BANDWIDTH.items():
        if k in name:
            return float(v)
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="timed GPU steps per case")
    ap.add_argument("--cpu-steps", type=int, default=10, help="timed CPU steps per case")
    ap.add_argument("--l0", default="0.02,0.015,0.01", help="particle spacings [m], comma-separated")
    ap.add_argument("--no-cpu", action="store_true", help="skip the CPU rows")
    ap.add_argument("--json", help="also write the rows to this file")
    a = ap.parse_args(argv)
    gi = gpu_info()
    import numba

    dev = gi["devices"][0]
    l0s = [float(x) for x in a.l0.split(",") if x]
    rows = []
    for l0 in l0s:
        g = time_backend("cuda", l0, a.steps)
        g32 = time_backend("cuda", l0, a.steps, "float32", split=False)
        f64, f32 = np.asarray(g["forces"]), np.asarray(g32["forces"])
        g["float32_force_change"] = float(np.max(np.abs(f32 - f64)) / max(np.max(np.abs(f64)), 1e-300))
        g["float32_particle_steps_per_s"] = g32["particle_steps_per_s"]
        rows.append(g)
        if not a.no_cpu:
            rows.append(time_backend("cpu", l0, a.cpu_steps))
        print(f"l0 = {l0:g} m done", file=sys.stderr)
    bw = bandwidth(dev["name"])
    print(f"\nGPU: {dev['name']} (cc {dev.get('compute_capability')}, {dev.get('memory_GiB')} GiB), "
          f"driver {gi['cuda_driver']}, CUDA runtime {gi['cuda_runtime']}, numba {numba.__version__}, "
          f"numba-cuda {gi['numba_cuda']}; CPU: {machine_name()}, "
          f"{os.cpu_count()} logical CPUs, {numba.config.NUMBA_NUM_THREADS} numba threads\n")
    print("| backend | l0 [m] | particles | ms/step | particle-steps/s | PPE it | "
          + " | ".join(f"{c} [ms]" for c in COLUMNS) + " | snapshot [ms] |")
    print("|---|---:|---:|---:|---:|---:|" + "---:|" * len(COLUMNS) + "---:|")
    for r in rows:
        st = r.get("ms_by_stage", {})
        print(f"| {r['backend']} | {r['l0_m']:g} | {r['particles']:,} | {r['ms_per_step']:.2f} | "
              f"{r['particle_steps_per_s']:.3g} | {r['ppe_iterations_mean']:.0f} | "
              + " | ".join(f"{st.get(c, float('nan')):.2f}" for c in COLUMNS) + f" | {r.get('ms_snapshot', 0):.1f} |")
    print()
    for r in rows:
        if r["backend"] != "cuda":
            continue
        cpu = next((c for c in rows if c["backend"] == "cpu" and c["l0_m"] == r["l0_m"]), None)
        ratio = f", {r['particle_steps_per_s'] / cpu['particle_steps_per_s']:.1f}x the CPU" if cpu else ""
        total = sum(r["ms_by_stage"].values())
        big = [c for c in COLUMNS if r["ms_by_stage"][c] > total / 3]
        note = ""
        if "ppe_solve" in big:
            gbs = r["ppe_solve_bytes_per_step"] / (r["ms_by_stage"]["ppe_solve"] * 1e-3) / 1e9
            note = (f"; PPE solve {r['ms_by_stage']['ppe_solve']:.2f} ms moves ~{r['ppe_solve_bytes_per_step'] / 1e6:.0f} MB"
                    f" per step = {gbs:.0f} GB/s" + (f" of ~{bw:.0f} GB/s peak" if bw else ""))
        print(f"l0 = {r['l0_m']:g} m: float32 changes the force history by {r['float32_force_change']:.2e} "
              f"(max |dF| / max |F| over {r['steps']} steps), float32 {r['float32_particle_steps_per_s']:.3g} "
              f"particle-steps/s{ratio}; stages over 1/3 of the step: {', '.join(big) or 'none'}{note}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"gpu": gi, "rows": [{k: v for k, v in r.items() if k != "forces"} for r in rows]}, fh, indent=1)


if __name__ == "__main__":
    main()
