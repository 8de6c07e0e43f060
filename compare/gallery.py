"""What the validation gallery's drivers (scripts/validate_*.py) share: launching a solver's command
line, telling a finished run folder from an unfinished one, the moving average of noisy MPS probe
series, the machine's load for the pages and the series labels of their plots."""
from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

import numpy as np


def launch(cmd: list[str], cwd: Path) -> None:
    """Run one solver command line (printed first) with one numba thread and OpenFOAM's project
    directory unless the environment sets them; a failed run raises CalledProcessError."""
    env = dict(os.environ)
    env.setdefault("NUMBA_NUM_THREADS", "1")
    env.setdefault("WM_PROJECT_DIR", "/usr/share/openfoam")
    print("[validate] " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, env=env, cwd=cwd)


def completed(out: Path) -> bool:
    """Whether the run folder ``out`` holds a finished run (summary.json status 'completed')."""
    try:
        return json.loads((Path(out) / "summary.json").read_text()).get("status") == "completed"
    except (OSError, ValueError):
        return False


def solver_list(ap, text: str) -> list[str]:
    """The ``--solver`` value as a list (comma-separated mps, foam); anything else is the parser's
    one-line error."""
    solvers = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in solvers if s not in ("mps", "foam")]
    if bad:
        ap.error(f"--solver {','.join(bad)}: allowed mps, foam")
    return solvers


def floats(text: str) -> list[float]:
    """A comma-separated list of resolutions (``--dx``, ``--cell-size``)."""
    return [float(v) for v in text.split(",") if v.strip()]


def moving_average(t, p, window: float):
    """Centred moving average of p over |t_j - t_i| <= window / 2 (any sampling; the ends average fewer)."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    c = np.concatenate([[0.0], np.cumsum(p)])
    lo = np.searchsorted(t, t - 0.5 * window * (1 + 1e-9), side="left")
    hi = np.searchsorted(t, t + 0.5 * window * (1 + 1e-9), side="right")
    return (c[hi] - c[lo]) / (hi - lo)


def machine_load() -> str:
    """The 1, 5 and 15 min load averages, as the pages print them."""
    try:
        return "load average %.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


def series_label(r: dict, lab: str) -> str:
    """Plot label of one run's series: solver and resolution, plus the MPS series' name (raw, smoothed)."""
    name = "MPS" if r["solver"] == "mps" else "VOF (interFoam)"
    return f"{name} {r['resolution']}" + ("" if r["solver"] == "foam" else f" {lab}")


def run_or_reuse(name: str, solver: str, tag: str, out: Path, reuse: bool, run) -> dict:
    """Run one solver into ``out`` (``run()``; skipped with ``reuse`` when ``out`` holds a completed run), read
    its summary.json and return the page's record: solver, resolution (``tag``), size, run folder, reused,
    status and wall time [s] (the solver's own, else this call's).  A run that did not complete is said."""
    w0 = time.time()
    reused = reuse and completed(out)
    if not reused:
        run()
    summ = json.loads((Path(out) / "summary.json").read_text())
    if summ.get("status") != "completed":
        print(f"{name} {solver} {tag}: run status {summ.get('status')!r}: {summ.get('message', '')}", flush=True)
    size = f"{summ['particles']['fluid']} fluid particles" if solver == "mps" else f"{summ['cells']} cells"
    return {"solver": solver, "resolution": tag, "size": size, "run": str(out), "reused": reused,
            "status": summ.get("status"), "wall_s": float(summ.get("wall_time_s") or (time.time() - w0))}
