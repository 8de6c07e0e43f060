"""Dam break of Lobovsky et al. 2014: wall pressures at the far-wall sensors, both solvers against the experiment (2D).

    .venv/bin/python scripts/validate_lobovsky.py [--solver mps,foam] [--dx 0.01[,0.005]] [--cell-size 0.01[,0.005]]
        [--t-end 1.3] [--out runs/validate] [--report reports/validate/lobovsky_2014.md] [--reuse]

Reference: Lobovsky L., Botia-Vera E., Castellana F., Mas-Soler J., Souto-Iglesias A. (2014), "Experimental
investigation of dynamic pressure loads during dam break", J. Fluids Struct. 48:407-434.  A water column
0.6 m long and H = 0.3 m high stands against the left wall of a tank 1.61 m long and is released at t = 0;
pressure sensors on the far (right) wall at z = 3, 15, 30 and 80 mm above the floor (sensors 1-4).  Data:
sensors 1, 3 and 4, p* = p / (rho g H) against t* = t sqrt(g / H), as digitised by PySPH
(data/lobovsky2014_dambreak_pressure.csv; sensor 2 is not in the source: simulated and plotted, not scored).

Runs ``mps run dam_break`` and ``foam_cases run --case dam_break_2d`` with that geometry (the 2D section; tank
height TANK_H = 1.2 m, closed: taller than the experiment's 0.6 m so that the run-up jet on the far wall never
meets a lid; with a 0.6 m lid the VOF jet at 10 mm reached it at t = 0.68 s; wall-pressure probes ``output.probes``
on the right wall at the four sensor heights) into ``OUT/lobovsky_2014-<solver>-<res>/`` (``--reuse``: an existing, completed run
folder is read instead of rerun), one run per listed resolution, reads ``probes.csv`` (t, p_k [Pa]; MPS: the
linear-kernel average of the wall particles' pressure within 2 l0 of the point, mps.outputs.probe_stencils;
VOF: p of the wall face nearest the point, foam_cases.results.probes_table) and scores, per sensor:

- arrival: the first t* at which p* exceeds P_ARR = 0.2 (linear interpolation between the bracketing samples,
  in the data's order for the experiment), simulation against experiment; dt_arr = t*_sim - t*_exp (> 0: late);
- impact peak: the largest p* for t* <= T_SPLIT = 4.5 (the first impact and the run-up; the data rise a second
  time from t* ~ 5.8 in all three sensors), and its t*, simulation against experiment; error (sim - exp) / exp;
- second peak: the same for T_SPLIT < t* <= 7 (the data's span ends at t* = 6.98);
- plateau: the mean p* over 4 <= t* <= 5.5 (between the two rises; the nearly hydrostatic load of the water
  gathered at the far wall), mean of the samples in that span for both;
- relative L2 and correlation over the experiment's span: the simulation linearly interpolated onto the
  experimental t*_k (all points within the simulated time), rel. L2 = ||p_sim(t*_k) - p*_k|| / ||p*_k||,
  correlation = Pearson's r of p_sim(t*_k) and p*_k.

MPS probe pressures are noisy (single-particle impacts on the wall particles), so each MPS series is scored
twice, clearly labelled: ``raw`` (every time step as written) and ``smoothed``, a centred moving average over a
fixed SMOOTH_S = 2 ms window (all samples with |t_j - t_i| <= 1 ms; 4-5 samples at l0 = 10 mm), of the order of
the time the impact front (2-3 m/s) takes to cross one 10 mm particle spacing.  The window was fixed before any
result was seen and is not tuned.  The VOF series is scored raw only.  No pass criterion is set here (issue 13
names none for this case); prints one line per run, series and sensor, writes a markdown page and a PNG of p*
against t* per sensor beside it.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tomllib
from pathlib import Path

import numpy as np

from compare.gallery import floats, launch, run_or_reuse, solver_list
from compare.gallery import machine_load as _load, moving_average as smooth, series_label as _label

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "lobovsky2014_dambreak_pressure.csv"
H, COLUMN, WIDTH, TANK_H = 0.3, 0.6, 1.61, 1.2  # m: column height H and length, tank length and height
SENSORS = {1: 0.003, 2: 0.015, 3: 0.030, 4: 0.080}  # sensor number: height above the floor [m] (far wall)
P_ARR = 0.2  # p* threshold of the arrival time
T_SPLIT, T_LAST = 4.5, 7.0  # t*: impact peak up to T_SPLIT, second peak from T_SPLIT to T_LAST
PLATEAU = (4.0, 5.5)  # t* span of the plateau mean
SMOOTH_S = 0.002  # s, MPS moving-average window (fixed in advance, not tuned)


def probe_points() -> list[list[float]]:
    """[x, y, z] [m] (tank coordinates, origin at the box centre) of the four sensors on the right wall."""
    return [[WIDTH / 2, 0.0, -TANK_H / 2 + z] for z in SENSORS.values()]


def read_data() -> dict:
    """{sensor: (t*, p*)} of the experiment, in the data's order (t* repeats on steep rises)."""
    d = np.loadtxt(DATA, delimiter=",", comments="#", skiprows=5)
    return {int(s): (d[d[:, 0] == s, 2], d[d[:, 0] == s, 3]) for s in np.unique(d[:, 0])}


def nondim(t, p, rho: float, g: float, h: float = H):
    """(t*, p*) = (t sqrt(g / H), p / (rho g H))."""
    return np.asarray(t, float) * math.sqrt(g / h), np.asarray(p, float) / (rho * g * h)


def arrival(ts, ps, threshold: float = P_ARR) -> float:
    """The first t* (in the given order) at which p* exceeds ``threshold``, linear between the bracketing
    samples; NaN if never."""
    ts, ps = np.asarray(ts, float), np.asarray(ps, float)
    hit = np.flatnonzero(ps > threshold)
    if hit.size == 0:
        return float("nan")
    k = hit[0]
    if k == 0:
        return float(ts[0])
    return float(ts[k - 1] + (threshold - ps[k - 1]) / (ps[k] - ps[k - 1]) * (ts[k] - ts[k - 1]))


def peak(ts, ps, t0: float, t1: float) -> tuple[float, float]:
    """(largest p*, its t*) over t0 < t* <= t1 (t0 = -inf: from the start); NaNs if no sample lies there."""
    ts, ps = np.asarray(ts, float), np.asarray(ps, float)
    sel = (ts > t0) & (ts <= t1)
    if not sel.any():
        return float("nan"), float("nan")
    k = np.argmax(np.where(sel, ps, -np.inf))
    return float(ps[k]), float(ts[k])


def window_mean(ts, ps, t0: float, t1: float) -> float:
    ts, ps = np.asarray(ts, float), np.asarray(ps, float)
    sel = (ts >= t0) & (ts <= t1)
    return float(ps[sel].mean()) if sel.any() else float("nan")


def _rel(a: float, b: float) -> float:
    return (a - b) / b if b else float("nan")


def score(ts, ps, te, pe, threshold: float = P_ARR) -> dict:
    """Metrics of the simulated series (t*_sim, p*_sim) against the experiment's (t*_k, p*_k) (module docstring)."""
    ts, ps = np.asarray(ts, float), np.asarray(ps, float)
    te, pe = np.asarray(te, float), np.asarray(pe, float)
    ok = np.isfinite(ps)
    ts, ps = ts[ok], ps[ok]
    sel = (te >= ts[0]) & (te <= ts[-1])
    if not sel.any():
        raise ValueError(f"no experimental point within the simulated t* = {ts[0]:.3g}-{ts[-1]:.3g}")
    tk, pk = te[sel], pe[sel]
    pi = np.interp(tk, ts, ps)
    corr = float(np.corrcoef(pi, pk)[0, 1]) if pi.std() > 0 and pk.std() > 0 else float("nan")
    out = {"n": int(tk.size), "t_span": [float(tk.min()), float(tk.max())],
           "rel_l2": float(np.linalg.norm(pi - pk) / np.linalg.norm(pk)), "corr": corr,
           "arr_sim": arrival(ts, ps, threshold), "arr_exp": arrival(te, pe, threshold)}
    out["arr_shift"] = out["arr_sim"] - out["arr_exp"]
    for key, (t0, t1) in (("peak1", (-np.inf, T_SPLIT)), ("peak2", (T_SPLIT, T_LAST))):
        (vs, tsk), (ve, tek) = peak(ts, ps, t0, t1), peak(te, pe, t0, t1)
        out[key] = {"sim": vs, "t_sim": tsk, "exp": ve, "t_exp": tek, "err": _rel(vs, ve)}
    ms, me = window_mean(ts, ps, *PLATEAU), window_mean(te, pe, *PLATEAU)
    out["plateau"] = {"sim": ms, "exp": me, "err": _rel(ms, me)}
    return out


def run_solver(solver: str, res: float, a, out: Path) -> None:
    py = sys.executable
    geo = [f"tank.width={WIDTH:g}", f"tank.height={TANK_H:g}", f"tank.fill={H / TANK_H:g}",
           f"initial.column_width={COLUMN:g}", f"initial.column_height={H:g}",
           "output.probes=" + json.dumps([[round(c, 6) for c in p] for p in probe_points()]).replace(" ", "")]
    sets = [x for g in geo for x in ("--set", g)]
    if solver == "mps":
        cmd = [py, "-m", "mps", "run", "dam_break", "--dx", f"{res:g}", "--t-end", str(a.t_end), *sets,
               "--set", "output.vtu=false", "--out", str(out), "--force", "--quiet"]
    else:
        cmd = [py, "-m", "foam_cases", "run", "--case", "dam_break_2d", "--set", f"foam.cell_size={res:g}", *sets,
               "--t-end", str(a.t_end), "--no-vtk", "--out", str(out), "--force"]
    launch(cmd, ROOT)


def read_probes(run: Path):
    """(t [s], (rows, 4) p [Pa]) of the run's probes.csv, and (rho, g) from its config.toml."""
    d = np.loadtxt(run / "probes.csv", delimiter=",", skiprows=1, ndmin=2)
    cfg = tomllib.loads((run / "config.toml").read_text())
    fl = cfg.get("fluid", {})
    return d[:, 0], d[:, 1:], float(fl.get("rho", 1000.0)), float(fl.get("g", 9.81))


def evaluate(run: Path, solver: str, data: dict, dx: float) -> dict:
    """{"series": {label: {sensor: (t*, p*)}}, "scores": {label: {sensor: score}}} of one run folder."""
    t, p, rho, g = read_probes(run)
    series = {}
    raw = {s: nondim(t, p[:, k], rho, g) for k, s in enumerate(SENSORS)}
    series["raw"] = raw
    if solver == "mps":
        series["smoothed"] = {s: (ts, smooth(t, p[:, k], SMOOTH_S) / (rho * g * H)) for k, (s, (ts, _)) in
                              enumerate(raw.items())}
    scores = {lab: {s: score(*ser[s], *data[s]) for s in data} for lab, ser in series.items()}
    return {"series": series, "scores": scores}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default="mps,foam", help="comma-separated: mps, foam")
    ap.add_argument("--dx", default="0.01", help="MPS particle spacing(s) l0 [m], comma-separated")
    ap.add_argument("--cell-size", default="0.01", help="OpenFOAM cell size(s) [m], comma-separated")
    ap.add_argument("--t-end", type=float, default=1.3, help="simulated time [s] (t* = 7.4; the data end at t* = 6.98)")
    ap.add_argument("--out", default="runs/validate")
    ap.add_argument("--report", default="reports/validate/lobovsky_2014.md")
    ap.add_argument("--reuse", action="store_true", help="read a completed run folder instead of rerunning it")
    a = ap.parse_args(argv)
    solvers = solver_list(ap, a.solver)
    data = read_data()
    load0 = _load()
    runs = []
    for solver in solvers:
        for res in floats(a.dx if solver == "mps" else a.cell_size):
            tag = f"dx{res:g}" if solver == "mps" else f"h{res:g}"
            out = (ROOT / a.out / f"lobovsky_2014-{solver}-{tag}").resolve()
            r = run_or_reuse("lobovsky", solver, tag, out, a.reuse, lambda: run_solver(solver, res, a, out))
            r.update({"spacing": res, **evaluate(out, solver, data, res)})
            for lab, sc in r["scores"].items():
                for s, v in sc.items():
                    print(f"lobovsky {solver} {tag} {lab} sensor {s}: arrival t* {v['arr_sim']:.3f} (exp {v['arr_exp']:.3f}, "
                          f"{v['arr_shift']:+.3f}); impact peak p* {v['peak1']['sim']:.3f} at {v['peak1']['t_sim']:.2f} "
                          f"(exp {v['peak1']['exp']:.3f} at {v['peak1']['t_exp']:.2f}, {v['peak1']['err']:+.1%}); "
                          f"plateau {v['plateau']['sim']:.3f} (exp {v['plateau']['exp']:.3f}); rel L2 {v['rel_l2']:.3f}, "
                          f"r {v['corr']:.3f} over {v['n']} points", flush=True)
            print(f"lobovsky {solver} {tag}: {r['size']}, wall {r['wall_s']:.0f} s", flush=True)
            runs.append(r)
    load1 = _load()
    report = ROOT / a.report
    write_report(report, runs, data, a, (load0, load1))
    print(f"[validate] wrote {a.report}")
    return 0


def plot(path: Path, runs: list, data: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(SENSORS), 1, figsize=(8, 2.6 * len(SENSORS)), sharex=True)
    for ax, (s, z) in zip(axes, SENSORS.items()):
        top = 0.0
        if s in data:
            te, pe = data[s]
            ax.plot(te, pe, "o-", ms=2.5, lw=0.8, color="k", zorder=5, label="experiment (Lobovsky et al. 2014)")
            top = max(top, float(pe.max()))
        for r in runs:
            for lab, ser in r["series"].items():
                ts, ps = ser[s]
                if r["solver"] == "mps" and lab == "raw":
                    ax.plot(ts, ps, "-", lw=0.4, alpha=0.45, label=_label(r, lab))
                else:
                    ax.plot(ts, ps, "--" if r["solver"] == "foam" else "-", lw=1.1, label=_label(r, lab))
                    top = max(top, float(np.nanmax(ps)))
        ax.set_ylim(-0.3, 1.25 * max(top, 1.0))
        ax.set_xlim(0, T_LAST + 0.5)
        ax.axhline(P_ARR, color="0.7", lw=0.6, ls=":")
        ax.set_ylabel("p* = p / (rho g H)")
        ax.set_title(f"sensor {s}, z = {z * 1000:g} mm" + ("" if s in data else " (no experimental data)"), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("t* = t sqrt(g/H)")
    fig.suptitle("Lobovsky et al. 2014 dam break, H = 0.3 m: far-wall pressure (raw MPS spikes may leave the axes)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _f(v: float, fmt: str = ".3f") -> str:
    return "n/a" if v != v else format(v, fmt)


def write_report(path: Path, runs: list, data: dict, a, loads=("", "")) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    png = path.with_suffix(".png")
    plot(png, runs, data)
    lines = [
        "# Dam break: far-wall pressures against Lobovsky et al. 2014 (2D section)",
        "",
        "Lobovsky, Botia-Vera, Castellana, Mas-Soler & Souto-Iglesias 2014, J. Fluids Struct. 48:407-434: a water column",
        f"{COLUMN:g} m long and H = {H:g} m high against the left wall of a tank {WIDTH:g} m long (here {TANK_H:g} m high and",
        "closed: the experiment's tank is 0.6 m high, and a 0.6 m lid is reached by the VOF run-up jet at 10 mm, t = 0.68 s),",
        "released at t = 0; pressure on the far wall at sensors 1-4, z = 3, 15, 30, 80 mm above the floor.",
        "Data: sensors 1, 3, 4 as digitised by PySPH (`data/lobovsky2014_dambreak_pressure.csv`; sensor 2 is not in the",
        "source and is shown, not scored).  p* = p / (rho g H) against t* = t sqrt(g / H).  The experiment is a 3D tank",
        "whose column is released by removing a gate (the paper gives the tank's width and the gate's motion); both runs",
        "here are 2D sections released at once.",
        "",
        "Probes: MPS (`mps.outputs.probe_stencils`): the linear-kernel average of the pressure of the wall particles within",
        "2 l0 of the sensor point (x = W/2); VOF (`foam_cases.results.probes_table`): p of the wall face nearest the point",
        "(p = 0 at the reference point in the air).",
        "",
        "Metrics per sensor (the simulation against the experiment):",
        "",
        f"- arrival: the first t* at which p* exceeds {P_ARR:g} (linear between samples); shift = sim - exp (> 0: late);",
        f"- impact peak: the largest p* for t* <= {T_SPLIT:g}, with its t*; error (sim - exp) / exp;",
        f"- second peak: the largest p* for {T_SPLIT:g} < t* <= {T_LAST:g} (the data rise a second time from t* ~ 5.8);",
        f"- plateau: the mean p* over {PLATEAU[0]:g} <= t* <= {PLATEAU[1]:g} (the water gathered at the far wall);",
        "- rel. L2 = ||p_sim(t*_k) - p*_k|| / ||p*_k|| and Pearson's r over the experimental points t*_k (the simulation",
        "  linearly interpolated onto them).",
        "",
        f"MPS series are scored twice: **raw** (every time step) and **smoothed**, a centred moving average over a fixed "
        f"{SMOOTH_S * 1000:g} ms window",
        "(fixed before any result was seen, not tuned).  The VOF series is scored raw.  No pass criterion is set for this case.",
        "",
        f"Command: `{' '.join([Path(sys.executable).name, 'scripts/validate_lobovsky.py', *sys.argv[1:]])}`",
        f"Machine load (1, 5, 15 min): {loads[0]} at the driver's start, {loads[1]} at its end (for reused runs: when this",
        "page was written, not when they ran).",
        "",
        f"![p* against t* per sensor, both solvers and the experiment]({png.name})",
        "",
        "| solver | resolution | size | wall [s] | status |",
        "|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(f"| {r['solver']} | {r['resolution']} | {r['size']} | {r['wall_s']:.0f}"
                     f"{' (reused)' if r['reused'] else ''} | {r['status']} |")
    lines += ["", "Arrival and peaks:", "",
              "| solver | resolution | series | sensor | arrival t* sim / exp (shift) | impact peak p* sim / exp (err) | "
              "at t* sim / exp | second peak p* sim / exp (err) | at t* sim / exp |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        for lab, sc in r["scores"].items():
            for s, v in sc.items():
                p1, p2 = v["peak1"], v["peak2"]
                lines.append(f"| {r['solver']} | {r['resolution']} | {lab} | {s} | {_f(v['arr_sim'])} / {_f(v['arr_exp'])} "
                             f"({_f(v['arr_shift'], '+.3f')}) | {_f(p1['sim'])} / {_f(p1['exp'])} ({_f(p1['err'], '+.0%')}) | "
                             f"{_f(p1['t_sim'], '.2f')} / {_f(p1['t_exp'], '.2f')} | {_f(p2['sim'])} / {_f(p2['exp'])} "
                             f"({_f(p2['err'], '+.0%')}) | {_f(p2['t_sim'], '.2f')} / {_f(p2['t_exp'], '.2f')} |")
    lines += ["", "Over the experiment's span:", "",
              "| solver | resolution | series | sensor | points | t* span | rel. L2 | r | plateau p* sim / exp (err) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        for lab, sc in r["scores"].items():
            for s, v in sc.items():
                pl = v["plateau"]
                lines.append(f"| {r['solver']} | {r['resolution']} | {lab} | {s} | {v['n']} | {v['t_span'][0]:.2f}-"
                             f"{v['t_span'][1]:.2f} | {v['rel_l2']:.3f} | {_f(v['corr'])} | {_f(pl['sim'])} / {_f(pl['exp'])} "
                             f"({_f(pl['err'], '+.0%')}) |")
    lines += ["", "Run folders: " + ", ".join(f"`{r['run']}`" for r in runs), ""]
    path.write_text("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
