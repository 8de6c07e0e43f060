"""Golden file of a coarse 2D run at 1.2 Hz (regression).  Regenerate only on purpose:

    make golden        (= python -m tests.mps.golden regenerate)

then review the diff of tests/mps/golden_cylinder_2d_f1.2.csv before committing it.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("golden_cylinder_2d_f1.2.csv")
ARGS = {"case": "cylinder_sway_2d", "overrides": [{"mps": {"dx": 0.02}}, {"motion": {"frequency": 1.2}},
                                                  {"time": {"t_end": 2.0, "output_interval": 0.0}}]}
EVERY = 10  # keep every 10th step (10 ms)


def simulate():
    from mps.run import Simulation, resolve_config

    cfg = resolve_config(ARGS["case"], ARGS["overrides"])
    res = Simulation(cfg).run(None, progress=False)
    return res.times, res.forces


COMMAND = "python -m tests.mps.golden regenerate"


def _commit() -> str:
    """The commit the numbers were made at; '+dirty' when product code (not tests/) had changes."""
    root = Path(__file__).resolve().parents[2]
    git = ["git", "-C", str(root)]
    head = subprocess.run(git + ["rev-parse", "--short=12", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(git + ["status", "--porcelain", "--", ".", ":!tests"], capture_output=True,
                           text=True).stdout.strip()
    return (head or "unknown") + ("+dirty" if dirty else "")


def regenerate():
    t, f = simulate()
    sel = slice(EVERY - 1, None, EVERY)
    data = np.column_stack([t[sel], f[sel]])
    header = (f"t,Fx,Fy,Fz  (cylinder_sway_2d, dx 0.02 m, 1.2 Hz, impulsive start)\n"
              f"made at commit {_commit()} by `{COMMAND}` (= make golden)")
    np.savetxt(GOLDEN, data, delimiter=",", header=header, fmt="%.10g")
    print(f"wrote {GOLDEN} ({len(data)} rows)")


if __name__ == "__main__":
    if sys.argv[1:] != ["regenerate"]:
        sys.exit("usage: python -m tests.mps.golden regenerate")
    regenerate()
