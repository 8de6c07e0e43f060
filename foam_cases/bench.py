"""Speed benchmark of the OpenFOAM cases: ``python -m foam_cases bench``.

Runs each (case, preset, np) sequentially into ``--out``/<case>-<res>-np<N>/ (smoke test and
VTK off: they are not what is measured) and prints one Markdown row per run: cells, time steps,
wall time per simulated second and cell-steps per second.  Nothing here is asserted; the numbers
go into BENCHMARKS.md with the machine they came from.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from sloshcase.provenance import machine_name as _cpu_name  # one definition of the machine's name

from . import config, openfoam, runner


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m foam_cases bench")
    p.add_argument("--case", default="cylinder_sway_2d")
    p.add_argument("--res", default="coarse", help="comma-separated presets")
    p.add_argument("--np", default="1,2", help="comma-separated process counts")
    p.add_argument("--t-end", type=float, default=1.0, help="simulated time per run [s]")
    p.add_argument("--freq", type=float, default=1.2)
    p.add_argument("--out", type=Path, default=Path("runs/bench-foam"))
    a = p.parse_args(argv)
    if openfoam.find() is None:
        print(f"foam_cases: {openfoam.missing_message()}")
        return 3
    rows = []
    print(f"machine: {_cpu_name()}, {os.cpu_count()} logical CPUs; case {a.case}, f = {a.freq:g} Hz, "
          f"t_end = {a.t_end:g} s")
    print("| case | preset | cells | np | steps | wall [s] | wall / simulated s | cell-steps/s | load avg |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for res in a.res.split(","):
        for n in (int(x) for x in a.np.split(",")):
            cfg = config.load(None, {"case": a.case, "motion": {"frequency": a.freq}, "time": {"t_end": a.t_end},
                                     "foam": {"res": res, "np": n, "vtk": False}})
            out = a.out / f"{a.case}-{res}-np{n}"
            s = runner.run(cfg, out, force=True, smoke=False, log=lambda *_: None)
            # the 1-minute load average after the run: a busy machine makes every number here slower
            s["load_average_1min"] = os.getloadavg()[0]
            rows.append(s)
            print(f"| {a.case} | {res} ({cfg.cell_size * 1000:g} mm) | {s['cells']} | {n} | {s['time_steps']} | "
                  f"{s['wall_time_s']:.1f} | {s['wall_time_per_simulated_second']:.1f} | "
                  f"{s['cell_steps_per_second']:.3g} | {s['load_average_1min']:.1f} |", flush=True)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"bench-{a.case}.json").write_text(json.dumps(
        {"machine": _cpu_name(), "cpus": os.cpu_count(), "runs": rows}, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
