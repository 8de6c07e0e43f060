"""`python -m compare {theory,score,report,run}`: the judge's command-line tool (STYLE 12)."""
from __future__ import annotations

import argparse
import json
import sys

from . import theory_cli
from .config import ConfigError


def _report(args) -> int:
    from . import report

    res = report.build(args.runs, args.out, args.freq, args.config)
    c = res["counts"]
    print(f"report: {res['report']}  (PASS {c['PASS']}, FAIL {c['FAIL']}, N/A {c['N/A']})")
    return 0


def _score(args) -> int:
    from . import report, score
    from .reference import thresholds

    runs = report.collect(args.runs)
    if not runs:
        raise ConfigError(f"no run folders (forces.csv + config.toml) under {', '.join(args.runs)}")
    thr = thresholds()
    groups = score.group_runs(runs)
    out = []
    for f, by in groups.items():
        if args.freq and not any(abs(f - g) < 1e-9 for g in args.freq):
            continue
        fs = score.score_frequency(f, {k: v[0] for k, v in by.items()}, thr)
        out.append(fs)
    if args.json:
        print(json.dumps([s.as_dict() for s in out], indent=2, default=report._json_default))
    else:
        for s in out:
            for v in s.verdicts:
                val = "—" if v.value is None else f"{v.value:.4g}"
                print(f"{v.frequency:>5g} Hz  {v.pair:<22} {v.metric:<13} {val:>9}  {v.verdict:<4}  {v.detail}")
    return 1 if args.strict and any(v.verdict == "FAIL" for s in out for v in s.verdicts) else 0


def _run(args) -> int:
    from . import orchestrate

    return orchestrate.main(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m compare", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("theory", help="linear sloshing theory: modes, modal masses, force amplitude",
                       description=theory_cli.__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    theory_cli.add_arguments(t)
    t.set_defaults(func=theory_cli.main)

    r = sub.add_parser("report", help="Markdown + HTML reports from run folders")
    r.add_argument("--runs", nargs="+", required=True, help="run folders, or folders holding run folders")
    r.add_argument("--out", required=True, help="report folder (pages are rewritten, runs never touched)")
    r.add_argument("--freq", type=float, nargs="*", help="only these frequencies [Hz]")
    r.add_argument("--config", help="case TOML for the theory when no run is given (e.g. data/case_paper.toml)")
    r.set_defaults(func=_report)

    s = sub.add_parser("score", help="pairwise PASS/FAIL verdicts from run folders")
    s.add_argument("--runs", nargs="+", required=True)
    s.add_argument("--freq", type=float, nargs="*")
    s.add_argument("--json", action="store_true")
    s.add_argument("--strict", action="store_true", help="exit 1 if any verdict is FAIL")
    s.set_defaults(func=_score)

    from . import natural, orchestrate
    orchestrate.add_parser(sub)
    natural.add_parser(sub)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
