"""Akyildiz & Unal 2006 pitched tank: wall pressures at transducers 2 and 8, both solvers against the experiment (2D).

    .venv/bin/python scripts/validate_akyildiz.py [--solver mps,foam] [--dx 0.01[,0.005]] [--cell-size 0.01]
        [--t-end 10] [--scheme corrected_ops] [--mps-set KEY=VALUE] [--out runs/validate]
        [--report reports/validate/akyildiz_2006.md] [--reuse]
    .venv/bin/python scripts/validate_akyildiz.py --write-motion   # (re)write data/akyildiz_unal2006_pitch_motion.csv

Reference: Akyildiz H., Unal N.E. (2006), "Sloshing in a three-dimensional rectangular tank: numerical simulation
and experimental validation", Ocean Eng. 33:2135-2149, Fig. 5.  A rectangular tank 0.92 m long (x), 0.46 m wide,
0.62 m high, 75 % full (water 0.465 m), pitched theta(t) = 4 deg sin(2 t) from the upright tank at rest.  Data:
transducer 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, 0.45 m), pressure in kPa against t, as digitised
by PySPH (data/akyildiz_unal2006_pitch_pressure.csv, positions and pivot as PySPH's sloshing_tank_pitch.py uses
them: the floor's centre line).

Runs ``mps run akyildiz_2006`` and ``foam_cases run --case akyildiz_2006_2d`` (the 2D x-z section; both drive the
tank with data/akyildiz_unal2006_pitch_motion.csv about motion.pivot = the floor centre) into
``OUT/akyildiz_2006-<solver>-<res>/`` (``--reuse``: a completed run folder is read instead of rerun), reads
``probes.csv`` (t, p_k [Pa] at the two transducers: MPS the linear-kernel average of the wall particles within
2 l0, VOF the wall face nearest the point) and scores each transducer over the experiment's span (its points
t_k within the simulated time, after T_SKIP = 0.5 s: the impulsive start's first-step pressure is not in the data):

- rel. L2 = ||p_sim(t_k) - p_k|| / ||p_k|| and Pearson's r of p_sim(t_k) and p_k (p_sim linearly interpolated);
- mean offset: mean of p_sim(t_k) minus mean of p_k [kPa] (the hydrostatic level at the transducer);
- first harmonic at the forcing frequency (omega = 2 rad/s): a least-squares fit c0 + a cos(omega t) + b sin(omega t)
  to each series at the t_k; amplitude sqrt(a^2 + b^2) [kPa] and phase; the phase difference sim - exp [deg]
  (> 0: the simulation leads).

MPS series are scored twice, labelled: ``raw`` (every step) and ``smoothed``, a centred moving average over a fixed
SMOOTH_S = 50 ms window (fixed before any result was seen: a tenth of the data's sample spacing of 0.37 s and 1/60
of the period).  The VOF series is scored raw.  No pass criterion is set (issue 13 names none for this case).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from compare.gallery import floats, launch, run_or_reuse, solver_list  # noqa: E402
from compare.gallery import machine_load as _load, moving_average as smooth, series_label as _label  # noqa: E402

DATA = ROOT / "data" / "akyildiz_unal2006_pitch_pressure.csv"
MOTION = ROOT / "data" / "akyildiz_unal2006_pitch_motion.csv"
TRANSDUCERS = {2: "+x wall, 0.17 m above the floor", 8: "-x wall, 0.45 m above the floor"}  # probe order p_0, p_1
THETA0_DEG, OMEGA = 4.0, 2.0  # pitch amplitude [deg] and circular frequency [rad/s]
T_SKIP = 0.5  # s: the scored span starts here
SMOOTH_S = 0.05  # s, MPS moving-average window (fixed in advance, not tuned)


def write_motion(path: Path = MOTION, t_end: float = 12.0, dt: float = 0.005) -> None:
    """The motion table theta(t) = 4 deg sin(2 t) every 5 ms (x = 0): what the cases read."""
    lines = [f"# Akyildiz & Unal 2006 pitch: theta(t) = {THETA0_DEG:g} deg sin({OMEGA:g} rad/s t) about motion.pivot "
             f"(the floor centre), t = 0..{t_end:g} s every {dt * 1000:g} ms;",
             "# written by scripts/validate_akyildiz.py --write-motion (a sine through the table: the cubic spline "
             "reproduces it to ~1e-10 rad).", "t,x,pitch"]
    for i in range(int(round(t_end / dt)) + 1):
        t = i * dt
        lines.append(f"{t:.3f},0,{THETA0_DEG * math.sin(OMEGA * t):.12g}")
    path.write_text("\n".join(lines) + "\n")


def read_data() -> dict:
    """{transducer: (t [s], p [kPa])} of the experiment."""
    d = np.loadtxt(DATA, delimiter=",", comments="#", skiprows=6)
    return {int(k): (d[d[:, 0] == k, 1], d[d[:, 0] == k, 2]) for k in np.unique(d[:, 0])}


def harmonic(t, p, omega: float = OMEGA) -> tuple[float, float, float]:
    """(mean c0, amplitude, phase [rad]) of the least-squares fit c0 + A sin(omega t + phase)."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    m = np.vstack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)]).T
    c0, a, b = np.linalg.lstsq(m, p, rcond=None)[0]
    return float(c0), float(math.hypot(a, b)), float(math.atan2(a, b))


def score(ts, ps, te, pe) -> dict:
    """Metrics of the simulated (t, p [kPa]) against the experiment's (module docstring)."""
    ts, ps, te, pe = (np.asarray(v, float) for v in (ts, ps, te, pe))
    ok = np.isfinite(ps)
    ts, ps = ts[ok], ps[ok]
    sel = (te >= max(ts[0], T_SKIP)) & (te <= ts[-1])
    if sel.sum() < 4:
        raise ValueError(f"fewer than 4 experimental points within the simulated t = {ts[0]:.3g}-{ts[-1]:.3g} s")
    tk, pk = te[sel], pe[sel]
    pi = np.interp(tk, ts, ps)
    hs, he = harmonic(tk, pi), harmonic(tk, pk)
    dphi = math.degrees(math.remainder(hs[2] - he[2], 2 * math.pi))
    return {"n": int(tk.size), "t_span": [float(tk.min()), float(tk.max())],
            "rel_l2": float(np.linalg.norm(pi - pk) / np.linalg.norm(pk)),
            "corr": float(np.corrcoef(pi, pk)[0, 1]) if pi.std() > 0 and pk.std() > 0 else float("nan"),
            "offset": float(pi.mean() - pk.mean()), "mean_sim": float(pi.mean()), "mean_exp": float(pk.mean()),
            "amp_sim": hs[1], "amp_exp": he[1], "amp_err": (hs[1] - he[1]) / he[1] if he[1] else float("nan"),
            "phase_deg": dphi}


def run_solver(solver: str, res: float, a, out: Path) -> None:
    py = sys.executable
    if solver == "mps":
        cmd = [py, "-m", "mps", "run", "akyildiz_2006", "--dx", f"{res:g}", "--t-end", str(a.t_end),
               "--set", "output.vtu=false", "--out", str(out), "--force", "--quiet"]
        if a.scheme:
            cmd += ["--set", f"mps.scheme={a.scheme}"]
        for kv in a.mps_set:
            cmd += ["--set", kv]
    else:
        cmd = [py, "-m", "foam_cases", "run", "--case", "akyildiz_2006_2d", "--set", f"foam.cell_size={res:g}",
               "--t-end", str(a.t_end), "--no-vtk", "--out", str(out), "--force"]
    launch(cmd, ROOT)


def read_probes(run: Path):
    """(t [s], (rows, 2) p [kPa]) of the run's probes.csv."""
    d = np.loadtxt(run / "probes.csv", delimiter=",", skiprows=1, ndmin=2)
    return d[:, 0], d[:, 1:] / 1000.0


def evaluate(run: Path, solver: str, data: dict) -> dict:
    t, p = read_probes(run)
    series = {"raw": {k: (t, p[:, i]) for i, k in enumerate(TRANSDUCERS)}}
    if solver == "mps":
        series["smoothed"] = {k: (t, smooth(t, p[:, i], SMOOTH_S)) for i, k in enumerate(TRANSDUCERS)}
    scores = {lab: {k: score(*ser[k], *data[k]) for k in data} for lab, ser in series.items()}
    return {"series": series, "scores": scores}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default="mps,foam", help="comma-separated: mps, foam")
    ap.add_argument("--dx", default="0.01", help="MPS particle spacing(s) l0 [m], comma-separated")
    ap.add_argument("--cell-size", default="0.01", help="OpenFOAM cell size(s) [m], comma-separated")
    ap.add_argument("--t-end", type=float, default=10.0, help="simulated time [s] (the data end at 9.8 s)")
    ap.add_argument("--out", default="runs/validate")
    ap.add_argument("--report", default="reports/validate/akyildiz_2006.md")
    ap.add_argument("--scheme", default="", help="mps.scheme (default: the case's); part of the MPS run folder's name")
    ap.add_argument("--mps-set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="extra MPS option (repeatable), e.g. mps.ppe_solver=amg mps.dt_mode=adaptive (speed only)")
    ap.add_argument("--reuse", action="store_true", help="read a completed run folder instead of rerunning it")
    ap.add_argument("--write-motion", action="store_true", help="write the motion table and stop")
    a = ap.parse_args(argv)
    if a.write_motion:
        write_motion()
        print(f"[validate] wrote {MOTION.relative_to(ROOT)}")
        return 0
    solvers = solver_list(ap, a.solver)
    data = read_data()
    load0 = _load()
    runs = []
    for solver in solvers:
        for res in floats(a.dx if solver == "mps" else a.cell_size):
            tag = (f"dx{res:g}" + (f"-{a.scheme}" if a.scheme else "")) if solver == "mps" else f"h{res:g}"
            out = (ROOT / a.out / f"akyildiz_2006-{solver}-{tag}").resolve()
            r = run_or_reuse("akyildiz", solver, tag, out, a.reuse, lambda: run_solver(solver, res, a, out))
            r.update({**evaluate(out, solver, data)})
            for lab, sc in r["scores"].items():
                for k, v in sc.items():
                    print(f"akyildiz {solver} {tag} {lab} transducer {k}: rel L2 {v['rel_l2']:.3f}, r {v['corr']:.3f}, "
                          f"mean {v['mean_sim']:.3f} vs {v['mean_exp']:.3f} kPa ({v['offset']:+.3f}), first harmonic "
                          f"{v['amp_sim']:.3f} vs {v['amp_exp']:.3f} kPa ({v['amp_err']:+.1%}), phase {v['phase_deg']:+.1f} deg "
                          f"over {v['n']} points", flush=True)
            print(f"akyildiz {solver} {tag}: {r['size']}, wall {r['wall_s']:.0f} s", flush=True)
            runs.append(r)
    write_report(ROOT / a.report, runs, data, (load0, _load()))
    print(f"[validate] wrote {a.report}")
    return 0


def plot(path: Path, runs: list, data: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(TRANSDUCERS), 1, figsize=(8, 5.6), sharex=True)
    for ax, (k, where) in zip(axes, TRANSDUCERS.items()):
        te, pe = data[k]
        lo, hi = float(pe.min()), float(pe.max())
        for r in runs:
            for lab, ser in r["series"].items():
                ts, ps = ser[k]
                if r["solver"] == "mps" and lab == "raw":
                    ax.plot(ts, ps, "-", lw=0.3, alpha=0.35, label=_label(r, lab))
                else:
                    ax.plot(ts, ps, "--" if r["solver"] == "foam" else "-", lw=1.1, label=_label(r, lab))
                    span = ts > T_SKIP
                    lo, hi = min(lo, float(np.nanmin(ps[span]))), max(hi, float(np.nanmax(ps[span])))
        ax.plot(te, pe, "o", ms=3.5, color="k", zorder=5, label="experiment (Akyildiz & Unal 2006)")
        pad = 0.15 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel("p [kPa]")
        ax.set_title(f"transducer {k} ({where})", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Akyildiz & Unal 2006, pitch 4 deg sin(2 t), 75 % full: wall pressure (raw MPS may leave the axes)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(path: Path, runs: list, data: dict, loads=("", "")) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    png = path.with_suffix(".png")
    plot(png, runs, data)
    lines = [
        "# Pitched tank: wall pressures against Akyildiz & Unal 2006 (2D section)",
        "",
        "Akyildiz & Unal 2006, Ocean Eng. 33:2135-2149, Fig. 5: a rectangular tank 0.92 m long, 0.46 m wide, 0.62 m high,",
        "75 % full (water 0.465 m), pitched theta(t) = 4 deg sin(2 t) from the upright tank at rest.  Both solvers run",
        "the 2D x-z section, driven by the same motion table (`data/akyildiz_unal2006_pitch_motion.csv`) about the",
        "floor's centre line (the pivot PySPH's `sloshing_tank_pitch.py` uses with these data; the paper's was not",
        "re-read).  Data: transducers 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, 0.45 m), as digitised by",
        "PySPH (`data/akyildiz_unal2006_pitch_pressure.csv`, kPa: the unit is not stated in the source; kPa fits the",
        "hydrostatic levels).",
        "",
        "Probes: MPS (`mps.outputs.probe_stencils`): the linear-kernel average of the wall particles' pressure within",
        "2 l0 of the point; VOF (`foam_cases.results.probes_table`): p of the wall face nearest the point.",
        "",
        f"Metrics per transducer, over the experiment's points after t = {T_SKIP:g} s (the simulation linearly interpolated",
        "onto them): rel. L2 = ||p_sim - p_exp|| / ||p_exp||, Pearson's r, the mean offset (sim - exp, kPa: the",
        "hydrostatic level), and the first harmonic at omega = 2 rad/s (a least-squares fit c0 + A sin(omega t + phi)):",
        "its amplitude against the experiment's and the phase difference (> 0: the simulation leads).",
        f"MPS series are scored **raw** and **smoothed** (centred moving average over a fixed {SMOOTH_S * 1000:g} ms window,",
        "chosen before any result was seen).  No pass criterion is set for this case.",
        "",
        f"Command: `{' '.join([Path(sys.executable).name, 'scripts/validate_akyildiz.py', *sys.argv[1:]])}`",
        f"Machine load (1, 5, 15 min): {loads[0]} at the driver's start, {loads[1]} at its end (for reused runs: when",
        "this page was written, not when they ran).",
        "",
        f"![wall pressure against t, both solvers and the experiment]({png.name})",
        "",
        "| solver | resolution | size | wall [s] | status |",
        "|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(f"| {r['solver']} | {r['resolution']} | {r['size']} | {r['wall_s']:.0f}"
                     f"{' (reused)' if r['reused'] else ''} | {r['status']} |")
    lines += ["", "| solver | resolution | series | transducer | points | rel. L2 | r | mean sim / exp [kPa] (offset) | "
              "first harmonic sim / exp [kPa] (err) | phase sim - exp [deg] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        for lab, sc in r["scores"].items():
            for k, v in sc.items():
                lines.append(f"| {r['solver']} | {r['resolution']} | {lab} | {k} | {v['n']} | {v['rel_l2']:.3f} | "
                             f"{v['corr']:.3f} | {v['mean_sim']:.3f} / {v['mean_exp']:.3f} ({v['offset']:+.3f}) | "
                             f"{v['amp_sim']:.3f} / {v['amp_exp']:.3f} ({v['amp_err']:+.0%}) | {v['phase_deg']:+.1f} |")
    lines += ["", "Run folders: " + ", ".join(f"`{r['run']}`" for r in runs), ""]
    path.write_text("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
