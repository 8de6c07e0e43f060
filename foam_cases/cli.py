"""Command line: ``python -m foam_cases cases`` and ``python -m foam_cases run ...``.

Every bad input ends in one line on stderr naming the key and what is allowed, exit status 2,
and nothing written.  A missing OpenFOAM gives one line and exit status 3; a failed OpenFOAM
stage (mesh, smoke test, solver) gives the message and the log's tail, exit status 1.  SIGINT or
SIGTERM makes interFoam write its fields and stop (exit status 130); ``run --resume RUN_DIR``
continues from the latest complete time folder.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sloshcase import cli as shared_cli
from sloshcase.cli import Flag

from . import config, openfoam, runner

#: This tool's own shortcuts; the shared ones (--freq, --amplitude, --fill, --ramp-time, --t-end,
#: --set, --out, --resume, --force) come from sloshcase.cli.
FOAM_FLAGS = (
    Flag("--res", "foam", "res", str, "coarse | medium | fine (foam.res)"),
    Flag("--mesh", "foam", "mesh", str, "castellated | ogrid (foam.mesh)"),
    Flag("--np", "foam", "np", int, "MPI processes (foam.np)"),
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line instead of usage + message
        print(f"foam_cases: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m foam_cases", description="OpenFOAM interFoam reference cases of the sloshing tank.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.add_parser("cases", help="list the registered cases")
    sub.add_parser("bench", help="speed benchmark (python -m foam_cases bench --help)", add_help=False)
    r = sub.add_parser("run", help="mesh, smoke-test and run one case into a run folder")
    r.add_argument("--case", help="cylinder_sway | cylinder_sway_2d | hydrostatic_cylinder_2d")
    r.add_argument("--config", type=Path, help="TOML run configuration (e.g. data/case_paper.toml)")
    shared_cli.add_case_flags(r, FOAM_FLAGS)
    shared_cli.add_run_folder_flags(r, out_type=Path)
    r.add_argument("--skip-smoke-test", action="store_true",
                   help="skip the at-rest smoke test (only for meshes already tested, e.g. in the test suite)")
    r.add_argument("--no-vtk", action="store_true", help="no foamToVTK snapshots")
    return p


def overrides(a: argparse.Namespace) -> dict:
    """--case, --set and the shortcut flags as one nested override dictionary (later ones win)."""
    o: dict = {}
    if a.case is not None:
        o["case"] = a.case
    for d in shared_cli.overrides(a, (*shared_cli.SHARED_FLAGS, *FOAM_FLAGS)):
        o = config.merge(o, d)
    if a.no_vtk:
        o = config.merge(o, {"foam": {"vtk": False}})
    return o


def cmd_cases() -> int:
    for name, spec in config.CASES.items():
        sizes = ", ".join(f"{k} {v * 1000:g} mm" for k, v in config.PRESETS[spec.dim].items())
        print(f"{name:24s} {spec.dim}D  {spec.doc}  Presets: {sizes}.")
    return 0


def _solve(call, out) -> tuple[dict | None, int]:
    """(summary, 0) from ``call()``, or (None, exit status) after one message on stderr; 3 when
    OpenFOAM is not installed (checked after the input, so bad input says so without OpenFOAM)."""
    if openfoam.find() is None:
        print(f"foam_cases: {openfoam.missing_message()}", file=sys.stderr)
        return None, 3
    try:
        return call(), 0
    except (config.ConfigError, runner.RunFolderError) as e:
        print(f"foam_cases: error: {e}", file=sys.stderr)
        return None, 2
    except runner.SmokeTestFailed as e:
        print(f"foam_cases: refusing the production run: {e}", file=sys.stderr)
        return None, 1
    except openfoam.FoamInterrupted as e:
        print(f"foam_cases: {str(e).splitlines()[0]}; continue with: python -m foam_cases run --resume {out}",
              file=sys.stderr)
        return None, 130
    except (openfoam.FoamError, OSError, RuntimeError) as e:
        print(f"foam_cases: run failed: {e}", file=sys.stderr)
        return None, 1


def cmd_resume(a: argparse.Namespace) -> int:
    given = [f"--{k.replace('_', '-')}" for k, v in vars(a).items()
             if k not in ("command", "resume") and v not in (None, False)]
    if given:
        print(f"foam_cases: error: --resume takes the configuration from RUN_DIR/config.toml; drop {', '.join(given)}",
              file=sys.stderr)
        return 2
    try:
        runner.check_resumable(a.resume)
    except (config.ConfigError, runner.RunFolderError) as e:
        print(f"foam_cases: error: {e}", file=sys.stderr)
        return 2
    s, rc = _solve(lambda: runner.resume(a.resume), a.resume)
    if s is None:
        return rc
    print(f"[foam_cases] {s['status']}: t = {s.get('simulated_time_s', float('nan')):g} s reached; results in {a.resume}")
    return 0 if s["status"] == "completed" else 1


def cmd_run(a: argparse.Namespace) -> int:
    if a.resume is not None:
        return cmd_resume(a)
    try:
        if a.out is None:
            raise config.ConfigError("foam_cases run needs --out DIR (or --resume RUN_DIR)")
        ov = overrides(a)
        if ov.get("case") == "hydrostatic_cylinder_2d" and a.amplitude:
            raise config.ConfigError("motion.amplitude: hydrostatic_cylinder_2d keeps the tank at rest; omit --amplitude")
        cfg = config.load(a.config, ov)
        out = a.out
        runner.rundir.check_out(out, a.force)  # before the OpenFOAM check; the lock is taken in runner.run
    except (config.ConfigError, runner.RunFolderError) as e:
        print(f"foam_cases: error: {e}", file=sys.stderr)
        return 2
    s, rc = _solve(lambda: runner.run(cfg, out, force=a.force, smoke=False if a.skip_smoke_test else None), out)
    if s is None:
        return rc
    cs = s.get("cell_steps_per_second")
    print(f"[foam_cases] {s['status']}: {s.get('cells')} cells, {s.get('time_steps')} steps, "
          f"{s.get('wall_time_s', float('nan')):.1f} s wall"
          + (f", {cs:.3g} cell-steps/s" if cs else "") + f"; results in {out}")
    return 0 if s["status"] == "completed" else 1


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        from . import bench
        return bench.main(argv[1:])
    a = _parser().parse_args(argv)
    if a.command == "cases":
        return cmd_cases()
    if a.command == "run":
        return cmd_run(a)
    _parser().print_help()
    return 2
