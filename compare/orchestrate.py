"""`python -m compare run`: run both solvers at given frequencies (reusing finished runs with the
same request), then report.  What the Makefile targets call; the Makefile holds no logic.

    python -m compare run --freq 1.2 --res coarse --backend cpu --np 1 --report reports/coarse
    python -m compare run --freq 1.2 --study --report reports/convergence-f1.2
    python -m compare run --res demo --report reports/demo

Each run goes to ``ROOT/RES/<solver>_<case>_f<F>_<res>_<hash>``, the hash being that of the request
(solver command and its arguments, minus the output folder).  A folder whose ``summary.json`` says
``completed`` and whose ``request.json`` matches is reused; an unfinished one is kept, renamed
``*.interrupted-N``, and the run is redone.  Nothing is overwritten.  Resolution presets:
``data/resolutions.toml``.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

from sloshcase.cli import SHARED, add_flag

from .config import ConfigError, data_dir, load_toml


def add_parser(sub):
    p = sub.add_parser("run", help="run MPS and OpenFOAM (reusing finished runs), then report",
                       description=__doc__)
    add_flag(p, SHARED["freq"], nargs="*", help="frequencies [Hz] (default: the preset's, else 1.2)")
    p.add_argument("--res", default="coarse", help="preset of data/resolutions.toml (demo|coarse|medium|paper)")
    p.add_argument("--study", action="store_true", help="the [convergence] preset: three resolutions each")
    p.add_argument("--solver", choices=["both", "mps", "openfoam"], default="both")
    p.add_argument("--backend", default="cpu", help="MPS backend (cpu|cuda)")
    p.add_argument("--np", type=int, default=1, help="OpenFOAM MPI processes")
    add_flag(p, SHARED["t_end"], help="override the preset's simulated time [s] (time.t_end)")
    p.add_argument("--root", default="runs", help="root folder of the run folders")
    p.add_argument("--report", help="write the report of these runs to this folder")
    p.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    p.set_defaults(func=main)


def preset(name: str) -> dict:
    table = load_toml(data_dir() / "resolutions.toml")
    if name not in table:
        raise ConfigError(f"unknown resolution preset {name!r}; valid: {', '.join(table)}")
    return table[name]


def _mps_available() -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec("mps.cli") is not None
    except (ImportError, ValueError):
        return False


def _mps_exe() -> list[str]:
    exe = Path(sys.executable).parent / "mps"
    if exe.is_file():
        return [str(exe)]
    return [sys.executable, "-c", "import sys; from mps.cli import main; sys.exit(main())"]


def requests(pre: dict, res_name: str, freqs, solver: str, backend: str, np_: int, t_end) -> list[dict]:
    """The solver invocations wanted, each {'solver', 'label', 'args'} (args without --out)."""
    t_end = float(t_end if t_end is not None else pre["t_end"])
    dxs = pre["mps_dx"] if isinstance(pre["mps_dx"], list) else [pre["mps_dx"]]
    fres = pre["foam_res"] if isinstance(pre["foam_res"], list) else [pre["foam_res"]]
    out = []
    for f in freqs:
        if solver in ("both", "mps"):
            for dx in dxs:
                out.append({"solver": "mps", "label": f"mps_{pre['mps_case']}_f{f:g}_dx{1000 * dx:g}mm",
                            "args": ["run", pre["mps_case"], "--dx", f"{dx:g}", "--freq", f"{f:g}",
                                     "--t-end", f"{t_end:g}", "--backend", backend]})
        if solver in ("both", "openfoam"):
            for r in fres:
                out.append({"solver": "openfoam", "label": f"foam_{pre['foam_case']}_f{f:g}_{r}",
                            "args": ["run", "--case", pre["foam_case"], "--freq", f"{f:g}", "--res", r,
                                     "--t-end", f"{t_end:g}", "--np", str(np_)]})
    return out


def folder(root: Path, res_name: str, req: dict) -> Path:
    key = json.dumps({"solver": req["solver"], "args": req["args"]}, sort_keys=True)
    h = hashlib.sha1(key.encode()).hexdigest()[:8]
    return root / res_name / f"{req['label']}_{h}"


def _completed(d: Path, req: dict) -> bool:
    try:
        summ = json.loads((d / "summary.json").read_text())
        done = json.loads((d / "request.json").read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return summ.get("status") == "completed" and done == req and (d / "forces.csv").is_file()


def ensure(req: dict, d: Path, dry: bool = False) -> tuple[Path, str]:
    """Run ``req`` into ``d`` unless a completed identical run is there.  Returns (d, status)."""
    if d.exists() and _completed(d, req):
        return d, "reused"
    cmd = (_mps_exe() if req["solver"] == "mps" else [sys.executable, "-m", "foam_cases"]) + req["args"] + ["--out", str(d)]
    if dry:
        print("would run:", " ".join(cmd))
        return d, "dry-run"
    if d.exists():
        n = 1
        while d.with_name(f"{d.name}.interrupted-{n}").exists():
            n += 1
        keep = d.with_name(f"{d.name}.interrupted-{n}")
        d.rename(keep)
        print(f"[compare] kept an unfinished run as {keep}")
    d.parent.mkdir(parents=True, exist_ok=True)
    if req["solver"] == "mps" and not _mps_available():
        print("[compare] the MPS command-line tool (mps.cli) is not installed yet: skipping the MPS run")
        return d, "unavailable"
    if req["solver"] == "openfoam" and shutil.which("interFoam") is None:
        print("[compare] OpenFOAM (interFoam) not found: skipping the OpenFOAM run; `make setup` installs it")
        return d, "unavailable"
    print("[compare] running:", " ".join(cmd), flush=True)
    rc = subprocess.call(cmd)
    if rc != 0 or not (d / "forces.csv").is_file():
        print(f"[compare] {req['solver']} run failed (exit {rc}); its folder is kept: {d}")
        return d, "failed"
    (d / "request.json").write_text(json.dumps(req, indent=2) + "\n")
    return d, "completed"


def main(args) -> int:
    name = "convergence" if args.study else args.res
    pre = preset(name)
    freqs = args.freq or pre.get("frequencies") or [1.2]
    root = Path(args.root)
    done, failed = [], []
    for req in requests(pre, name, freqs, args.solver, args.backend, args.np, args.t_end):
        d, status = ensure(req, folder(root, name, req), args.dry_run)
        print(f"[compare] {req['label']}: {status} -> {d}")
        if status in ("reused", "completed"):
            done.append(d)
        elif status == "failed":
            failed.append(d)
    if args.report and done and not args.dry_run:
        from . import report

        res = report.build(done, args.report, freqs)
        c = res["counts"]
        print(f"[compare] report: {Path(res['report']).resolve()}  (PASS {c['PASS']}, FAIL {c['FAIL']}, N/A {c['N/A']})")
    elif args.report and not done and not args.dry_run:
        print("[compare] no run finished: no report")
    if args.dry_run:
        return 0
    return 1 if failed or not done else 0
