"""Fixed against adaptive time step on one case, both run in this one invocation (issue 12, item 1):
steps, wall time and the per-cycle peaks of scripts/force_noise.py (raw and 10 Hz low-passed).

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/dt_compare.py [--dx 0.02] [--freq 1.2] [--t-end 4]
        [--t0 2] [--out runs/dt_compare] [--set KEY=VALUE ...] [--adaptive-set KEY=VALUE ...]

Each variant is a plain `mps run` (subprocess, one after the other); the load average is printed
before and after, since the ratio is only meaningful when both saw the same machine.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="cylinder_sway_2d")
    ap.add_argument("--dx", default="0.02")
    ap.add_argument("--freq", default="1.2")
    ap.add_argument("--t-end", default="4")
    ap.add_argument("--t0", default="2")
    ap.add_argument("--out", default="runs/dt_compare")
    ap.add_argument("--set", action="append", default=[], help="override for both variants")
    ap.add_argument("--adaptive-set", action="append", default=[], help="override for the adaptive variant only")
    a = ap.parse_args(argv)
    from sloshcase.provenance import machine_name

    base = ["run", a.case, "--dx", a.dx, "--freq", a.freq, "--t-end", a.t_end, "--set", "time.output_interval=0",
            "--quiet", "--force"] + [x for s in a.set for x in ("--set", s)]
    variants = {"fixed": [], "adaptive": ["--set", 'mps.dt_mode="adaptive"'] + [x for s in a.adaptive_set for x in ("--set", s)]}
    load0 = os.getloadavg()
    rows = {}
    for name, extra in variants.items():
        out = Path(a.out) / name
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "mps", *base, *extra, "--out", str(out)], capture_output=True, text=True)
        wall = time.perf_counter() - t
        if p.returncode != 0:
            print(f"{name}: failed: {p.stderr.strip()}", file=sys.stderr)
            rows[name] = None
            continue
        s = json.loads((out / "summary.json").read_text())
        fn = subprocess.run([sys.executable, str(HERE / "force_noise.py"), str(out), "--t0", a.t0, "--t1", a.t_end],
                            capture_output=True, text=True, check=True)
        rows[name] = {"steps": s["steps"], "wall_s": s["wall_time_s"], "process_s": wall,
                      "ppe_iterations_mean": s["ppe_iterations_mean"], "noise": json.loads(fn.stdout),
                      "dt": s.get("adaptive_dt")}
    print(f"machine: {machine_name()}, NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'all')}, load average "
          f"{load0[0]:.2f} before, {os.getloadavg()[0]:.2f} after")
    print(f"{a.case} --dx {a.dx} --freq {a.freq} --t-end {a.t_end}, peaks over [{a.t0}, {a.t_end}] s {' '.join(a.set)}\n")
    print("| dt | steps | wall s (loop) | PPE it/step | Fx raw peak N | Fx 10 Hz peak N | Fx_wp 10 Hz peak N | phase deg |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in rows.items():
        if r is None:
            print(f"| {name} | failed | | | | | | |")
            continue
        fx, fw = r["noise"]["Fx"], r["noise"]["Fx_wp"]
        print(f"| {name} | {r['steps']} | {r['wall_s']:.1f} | {r['ppe_iterations_mean']:.1f} | {fx['raw_peak']} | "
              f"{fx['lowpass_peak']} | {fw['lowpass_peak']} | {fx['phase_deg']} |")
    if rows.get("fixed") and rows.get("adaptive"):
        f, d = rows["fixed"], rows["adaptive"]
        print(f"\nadaptive / fixed: steps {d['steps'] / f['steps']:.3f}, wall {d['wall_s'] / f['wall_s']:.3f}, "
              f"10 Hz peak Fx {d['noise']['Fx']['lowpass_peak'] / f['noise']['Fx']['lowpass_peak'] - 1:+.2%}, "
              f"Fx_wp {d['noise']['Fx_wp']['lowpass_peak'] / f['noise']['Fx_wp']['lowpass_peak'] - 1:+.2%}")
        print(f"adaptive dt: {json.dumps(d['dt'])}")
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "dt_compare.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
