"""Command line: ``mps run | cases | show-config | info`` (also ``python -m mps``); ``mps run --resume
RUN_DIR`` continues a run from its newest valid checkpoint.

Every mistake in the input is answered by one line on stderr and exit code 2; a run that fails
exits 1 and keeps what it wrote; an interrupted run exits 130.
"""
from __future__ import annotations

import argparse
import json
import sys

from sloshcase import cli as shared_cli
from sloshcase.cli import Flag
from sloshcase.rundir import RunFolderError

from . import config as C

#: This tool's own shortcuts; the shared ones (--freq, --amplitude, --fill, --ramp-time, --t-end,
#: --set, --out, --resume, --force) come from sloshcase.cli.
MPS_FLAGS = (
    Flag("--dx", "mps", "dx", float, "particle spacing l0 [m] (mps.dx)"),
    Flag("--dt", "mps", "dt", float, "time step [s] (mps.dt; 0 = automatic)"),
    Flag("--dim", "mps", "dim", int, "2 or 3 (mps.dim)"),
)
FLAGS = (*shared_cli.SHARED_FLAGS, *MPS_FLAGS)


def _overrides(args) -> list[dict]:
    return shared_cli.overrides(args, FLAGS)


def _report(res) -> int:
    s = res.summary
    print(f"{s['status']}: {s['steps']} steps, {s['particles']['total']} particles, "
          f"{s['wall_time_s']:.1f} s wall, {s['particle_steps_per_s']:.3g} particle-steps/s, "
          f"PPE iterations mean {s['ppe_iterations_mean']:.1f} -> {res.run_dir}")
    return 0


def _estimate_line(line: str) -> None:
    """The run's size and time estimate (mps.preflight), on stdout before the particles are built."""
    print(f"mps: {line}", flush=True)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mps", description="MPS sloshing solver (Tian & Wan 2019 method), CPU and CUDA.")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a registered case or a TOML case file")
    r.add_argument("case", nargs="?", help="case name (see `mps cases`) or path to a .toml file with a top-level `case` key")
    shared_cli.add_case_flags(r, MPS_FLAGS)
    shared_cli.add_run_folder_flags(r)
    r.add_argument("--backend", default="cpu", help="cpu (default) or cuda")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    c = sub.add_parser("cases", help="list the registered cases")
    c.add_argument("--verbose", "-v", action="store_true", help="print each case's docstring")
    s = sub.add_parser("show-config", help="print the merged configuration of a case as TOML")
    s.add_argument("case")
    s.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE")
    sub.add_parser("info", help="backends, devices and library versions")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    from .cases import REGISTRY
    from .run import RunError, resolve_config, resume_run, run_case

    try:
        if args.cmd == "cases":
            for name, case in REGISTRY.items():
                first = case.doc.splitlines()[0] if case.doc else ""
                print(f"{name:22s} {first}")
                if args.verbose:
                    print("    " + "\n    ".join(case.doc.splitlines()[1:]) + "\n")
            return 0
        if args.cmd == "show-config":
            cfg = resolve_config(args.case, [C.parse_override(s) for s in (args.set or [])])
            print(C.to_toml(cfg.to_dict()), end="")
            return 0
        if args.cmd == "info":
            print(json.dumps(info(), indent=2))
            return 0
        if args.resume is not None:
            shared_cli.refuse_with_resume(args, FLAGS, also={"case": args.case, "--out": args.out, "--force": args.force})
            res = resume_run(args.resume, backend=args.backend, argv=["mps", *argv],
                             progress=False if args.quiet else None, report=_estimate_line)
            return _report(res)
        if args.case is None or args.out is None:
            raise C.ConfigError("mps run needs a CASE and --out DIR (or --resume RUN_DIR)")
        cfg = resolve_config(args.case, _overrides(args))
        res = run_case(cfg, args.out, backend=args.backend, force=args.force, argv=["mps", *argv],
                       progress=False if args.quiet else None, report=_estimate_line)
        return _report(res)
    except (C.ConfigError, RunFolderError) as e:  # bad input, or a run folder in use / not empty
        print(f"mps: error: {e}", file=sys.stderr)
        return 2
    except RunError as e:
        print(f"mps: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        print(f"mps: {e or 'interrupted'}", file=sys.stderr)
        return 130
    except Exception as e:  # the backend may be unavailable (BackendError) etc.
        from .backends.base import BackendError

        if isinstance(e, BackendError):
            print(f"mps: error: {e}", file=sys.stderr)
            return 2
        raise


def info() -> dict:
    import platform

    import numba
    import numpy

    out = {"python": platform.python_version(), "numpy": numpy.__version__, "numba": numba.__version__,
           "cpu": {"threads": numba.get_num_threads(), "machine": platform.machine()}}
    try:
        from .backends.cuda import info as cuda_info

        out["cuda"] = cuda_info()
    except Exception as e:  # no CUDA backend or libraries: say why
        out["cuda"] = {"available": False, "reason": str(e).splitlines()[0] if str(e) else type(e).__name__}
    return out


if __name__ == "__main__":
    sys.exit(main())
