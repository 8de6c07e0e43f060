"""Reports: Markdown + self-contained HTML per frequency and one for the sweep.

    python -m compare report --runs RUN_OR_ROOT [...] --out reports/coarse [--freq 1.2 ...]

Each frequency page has the force histories of both solvers with the tank motion and linear theory,
the spectra, free-surface snapshots at matching phases, the metrics and the score table, the
resolution study when three resolutions exist, and every run's provenance.  The sweep page
(``index.md`` / ``index.html``) has the peak force against frequency with all four sources and the
verdict summary.  ``scores.json`` holds the same numbers for machines.
"""
from __future__ import annotations

import base64
import html
import json
import math
import re
from pathlib import Path

import numpy as np

from sloshcase.motion import from_config as motion_from_config

from . import figures, score, snapshots
from . import theory as th
from .config import ConfigError
from .reference import thresholds
from .runs import Run, find_runs, load_run


def collect(paths) -> list[Run]:
    """Runs from run folders or from folders that contain run folders."""
    out, seen = [], set()
    for p in map(Path, paths):
        if not p.exists():
            raise ConfigError(f"no such run folder or folder of runs: {p}")
        found = [load_run(p)] if (p / "forces.csv").is_file() else find_runs(p)
        for r in found:
            key = r.path.resolve()
            if key not in seen:
                seen.add(key)
                out.append(r)
    return out


def fdir(f: float) -> str:
    return f"f{f:g}" if "." in f"{f:g}" else f"f{f:g}.0"


# --------------------------------------------------------------------------- markdown helpers

def md_table(head, rows) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _fmt(v, spec=".4g"):
    if v is None:
        return "—"
    if isinstance(v, float) and not math.isfinite(v):
        return "∞ (resonance)" if v > 0 else "nan"
    return format(v, spec)


def metrics_rows(fs: score.FrequencyScore):
    rows = []
    for key, m in fs.metrics.items():
        dp = m.double or {}
        rows.append([m.label, _fmt(m.resolution * 1000 if m.resolution else None, "g") + " mm",
                     f"[{m.window.t0:.3g}, {m.window.t1:.3g}] s, {m.window.cycles}",
                     f"{m.peak.mean:.4g} ± {m.peak.std:.2g} ({m.peak.min:.4g}–{m.peak.max:.4g})",
                     f"{m.peak_raw.mean:.4g}",
                     _fmt(dp.get("first_mean")), _fmt(dp.get("second_mean")),
                     _fmt(dp.get("double_fraction"), ".2f"),
                     f"{m.harmonic_amplitudes[0]:.4g}", f"{m.phase_deg:.1f}", f"{m.rms:.4g}",
                     f"{m.dominant_hz:.4g}",
                     f"{m.free_hz:.4g} Hz, {m.free_amplitude:.3g} N" if m.free_hz else "not separable",
                     f"{m.fz_mean:.4g}",
                     f"{m.spike[0]:.4g} @ {m.spike[1]:.3g} s; {m.impulse:.4g} N s"])
    if fs.theory:
        t = fs.theory
        rows.append(["linear theory", "converged FE", "steady", _fmt(t.amplitude), "", "", "", "",
                     _fmt(t.amplitude), f"{t.phase_deg:.0f}", _fmt(t.amplitude / math.sqrt(2)),
                     f"{fs.frequency:g}", f"f_1 = {t.f1:.5g} Hz", f"-{_fmt(t.weight)}", f"impulse {_fmt(t.impulse)} N s"])
    if fs.paper:
        p = fs.paper
        rows.append(["paper (Tian & Wan 2019)", "l0 = 10 mm, 3D", "?", f"~{p['peak_force_n']:g}", "",
                     _range(p.get("first_peak_range_n")), _range(p.get("second_peak_range_n")),
                     p.get("shape", ""), "", "", "", "", "", "", ""])
    return rows


METRIC_HEAD = ["source", "resolution", "window, cycles", "peak max(abs Fx) [N] mean ± std (min–max)",
               "raw peak [N]", "1st peak [N]", "2nd peak [N]", "double-peak share",
               "1st harmonic [N]", "phase vs x [deg]", "RMS [N]", "dominant [Hz]", "free sloshing", "mean Fz [N]", "start spike [N]; impulse"]


def _range(r):
    return f"{r[0]:g}–{r[1]:g}" if r else ""


def verdict_rows(fs):
    return [[v.pair, v.metric, _fmt(v.value), _fmt(v.threshold), f"**{v.verdict}**", v.detail]
            for v in fs.verdicts]


def provenance_rows(runs):
    rows = []
    for r in runs:
        p, s = r.provenance, r.summary
        cmd = p.get("command_line", "")
        cmd = " ".join(cmd) if isinstance(cmd, list) else str(cmd)
        counts = ", ".join(f"{k} {s[k]}" for k in ("n_fluid", "fluid_particles", "n_particles", "particles",
                                                     "cells", "n_cells") if k in s)
        rows.append([r.label, f"`{r.path}`", str(p.get("git_revision", "?"))[:10] +
                     (" (dirty)" if p.get("git_dirty") else ""),
                     str(p.get("backend", p.get("openfoam_version", ""))), str(p.get("device", p.get("host", ""))),
                     counts or "—", _fmt(s.get("wall_time_s", s.get("wall_time"))), str(s.get("status", "?")),
                     f"`{cmd}`" if cmd else "—"])
    return rows


PROV_HEAD = ["solver", "run folder", "git", "backend / version", "device / host", "counts",
             "wall time [s]", "status", "command"]


# --------------------------------------------------------------------------- HTML

def md_to_html(md: str, base: Path, title: str) -> str:
    """Enough Markdown for these reports (headings, tables, images, paragraphs, code, bold),
    with every image embedded as a data URI: the page is self-contained."""
    out, in_table = [], False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if all(re.fullmatch(r"-+", c) for c in cells):
                continue
            if not in_table:
                out.append("<table>")
                in_table = True
                out.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
            else:
                out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            out.append("</table>")
            in_table = False
        m = re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", line.strip())
        if m:
            out.append(_img(base / m.group(2), m.group(1)))
        elif line.startswith("#"):
            n = len(line) - len(line.lstrip("#"))
            out.append(f"<h{n}>{_inline(line[n:].strip())}</h{n}>")
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
    if in_table:
        out.append("</table>")
    css = ("body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}"
           "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
           "td,th{border:1px solid #bbb;padding:3px 6px}th{background:#eee}"
           "img{max-width:100%}code{background:#f4f4f4}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{css}</style></head><body>\n" + "\n".join(out) + "\n</body></html>\n")


def _inline(s: str) -> str:
    s = html.escape(s)
    s = re.sub(r"\*\*(.+?)\*\*", lambda m: _verdict_span(m.group(1)), s)
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    s = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"<a href='\2'>\1</a>", s)
    return s


def _verdict_span(t):
    color = {"PASS": "#1a7f37", "FAIL": "#cf222e", "N/A": "#6e7781"}.get(t)
    return f"<b style='color:{color}'>{t}</b>" if color else f"<b>{t}</b>"


def _img(path: Path, alt: str) -> str:
    if not path.is_file():
        return f"<p><i>missing figure {html.escape(str(path.name))}</i></p>"
    data = base64.b64encode(path.read_bytes()).decode()
    return f"<figure><img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'/>" \
           f"<figcaption>{html.escape(alt)}</figcaption></figure>"


# --------------------------------------------------------------------------- pages

def frequency_page(f: float, by_solver: dict, thr: dict, out: Path, case_config: dict | None):
    """Write out/<fdir>/report.md + report.html; return the FrequencyScore and the study list."""
    d = out / fdir(f)
    d.mkdir(parents=True, exist_ok=True)
    primary = {k: v[0] for k, v in by_solver.items() if k in ("mps", "openfoam")}
    fs = score.score_frequency(f, primary, thr, case_config)
    cfg = next((r.config for r in primary.values()), case_config)
    lines = [f"# Sloshing force at f = {f:g} Hz", ""]
    case = score.case_of(cfg) if cfg else None
    if case:
        tk, mo = case.tank, case.motion
        lines.append(f"Tank: {tk.shape}, R = {tk.radius} m, L = {tk.length} m, "
                     f"fill {tk.fill}; sway x = A sin(2 pi f t), A = {mo.amplitude} m, "
                     f"ramp {mo.ramp_time} s (0 = impulsive). Force Fx of the liquid on the whole tank.")
    if fs.missing:
        lines.append(f"Missing sources: {', '.join(fs.missing)}.")
    lines.append("")
    # theory history with the same start
    th_hist = None
    if cfg is not None and primary:
        any_run = next(iter(primary.values()))
        modes = score.theory_modes(cfg)
        if th.resonant_mode(modes, 2 * math.pi * f) is None:
            tt = np.linspace(0.0, float(any_run.t[-1]), max(2000, int(any_run.t[-1] * f * 200)))
            try:
                if case.motion.kind == "sine" and case.motion.phase == 0.0 and case.motion.stop_time == 0.0:
                    ft, _ = th.force_history(modes, tt, any_run.amplitude, f, case.tank.length, any_run.ramp_time)
                else:  # a phase, a stop or a motion table: the same modal equations driven by x_T''(t)
                    ft, _ = th.motion_force_history(modes, tt, motion_from_config(case.motion), case.tank.length)
                th_hist = (tt, ft)
            except ValueError:
                th_hist = None
    if primary:
        figures.history(d / "history.png", primary, fs.metrics, f, th_hist,
                        float(fs.paper["peak_force_n"]) if fs.paper else None)
        figures.spectrum(d / "spectrum.png", primary, fs.metrics, f, fs.theory.f1 if fs.theory else None)
        lines += ["## Force histories", "", "![Fx of both solvers, tank motion, linear theory](history.png)", "",
                  f"Peaks are taken after a zero-phase low-pass at {fs.metrics[next(iter(fs.metrics))].lowpass_hz:g} Hz "
                  "(the raw peak is listed too); the start spike is excluded from the statistics.", "",
                  "![Spectrum of Fx](spectrum.png)", ""]
    lines += ["## Metrics", "", md_table(METRIC_HEAD, metrics_rows(fs)), "",
              "## Scores", "", md_table(["pair", "metric", "value", "threshold", "verdict", "detail"],
                                         verdict_rows(fs)), "",
              "Thresholds: `data/thresholds.toml`; paper values: `data/paper_tian_wan_2019.toml`.", ""]
    # snapshots
    snap_rows = _snapshot_rows(primary, fs, d, cfg)
    if snap_rows:
        lines += ["## Free surface at matching phases (cf. paper Fig. 5)", ""]
        for ph, imgs in snap_rows:
            for label, name in imgs:
                lines += [f"![{label}, phase {ph:g} of the last cycle]({name})"]
        lines.append("")
    # resolution studies
    studies = []
    for k, lst in by_solver.items():
        with_h = [r for r in lst if r.resolution is not None]
        hs = sorted({r.resolution for r in with_h})
        if len(hs) >= 3:
            pick = [next(r for r in with_h if r.resolution == h) for h in hs[:3]]
            try:
                studies.append(score.resolution_study(pick, thr))
            except (ValueError, ZeroDivisionError) as e:
                lines.append(f"Resolution study of {k} failed: {e}")
    if studies:
        figures.convergence(d / "convergence.png", studies)
        lines += ["## Resolution study", "", "![Peak force against resolution](convergence.png)", "",
                  md_table(["solver", "h [mm] (fine, medium, coarse)", "peak [N]", "observed order",
                            "extrapolated [N]", "GCI fine", "verdict"],
                           [[s["solver"], ", ".join(f"{1000 * h:g}" for h in s["h"]),
                             ", ".join(f"{p:.4g}" for p in s["phi"]), _fmt(s["order"], ".2f") +
                             (" (oscillatory)" if s["oscillatory"] else ""), _fmt(s["extrapolated"]),
                             f"{100 * s['gci_fine']:.2f} %", f"**{s['verdict']}**"] for s in studies]), ""]
    lines += ["## Provenance", "", md_table(PROV_HEAD, provenance_rows([r for v in by_solver.values() for r in v])), ""]
    md = "\n".join(lines)
    (d / "report.md").write_text(md)
    (d / "report.html").write_text(md_to_html(md, d, f"Sloshing force at {f:g} Hz"))
    return fs, studies


def _snapshot_rows(primary, fs, d: Path, cfg):
    radius = score.case_of(cfg or {}).tank.radius
    rows = {}
    for key, run in primary.items():
        pvd = run.snapshots_pvd
        if pvd is None:
            continue
        try:
            entries = snapshots.read_pvd(pvd)
        except OSError:
            continue
        m = fs.metrics[key]
        for ph, t, path, got in snapshots.pick(entries, run.frequency, m.window.t1 - 1.0 / run.frequency):
            name = f"snap_{key}_{int(round(100 * ph)):02d}.png"
            if not path.is_file():
                continue
            shift = float(np.interp(t, run.t, run.x_tank))
            snapshots.render(path, d / name, key, f"{run.label} t = {t:.3f} s (phase {got:.2f}), tank frame",
                             radius, shift)
            rows.setdefault(ph, []).append((f"{run.label} t = {t:.3f} s", name))
    return sorted(rows.items())


#: report pages that other make targets write beside this one (reports/<name>/...): validation
#: gallery (`make validate`) and the MPS free-decay table (`make damping`)
SIBLINGS = (("validate", "Validation against experiments (`make validate`)"),
            ("damping", "MPS free decay per scheme (`make damping`)"))


def sibling_reports(out: Path) -> list[tuple[str, str]]:
    """(title, relative link) of the sibling report pages that exist next to ``out``."""
    found = []
    for name, title in SIBLINGS:
        d = out.parent / name
        for page in sorted(d.glob("*.md")) if d.is_dir() else ():
            label = title if page.name == "index.md" else f"{title}: {page.stem}"
            found.append((label, f"../{name}/{page.name}"))
    return found


def sweep_page(scores, studies, out: Path, runs: list[Run], config: dict | None):
    lines = ["# Sloshing validation: frequency sweep", ""]
    cfg = config or (runs[0].config if runs else None)
    case = score.case_of(cfg or {})  # no config at all: the shared defaults (the paper's case)
    modes = score.theory_modes(case) if cfg else None
    length, amp = case.tank.length, case.motion.amplitude
    if scores:
        figures.sweep(out / "sweep.png", scores, modes, length, amp)
        lines += ["![Peak force against frequency, all sources](sweep.png)", ""]
    if modes is not None:
        lines += [f"Linear theory (`python -m compare theory`): m_L = {modes.liquid_mass * length:.5g} kg, "
                  f"frozen-surface mass m_0/m_L = {modes.impulsive_mass / modes.liquid_mass:.5g}; "
                  "sway modes (odd in x):", "",
                  md_table(["mode", "f_n [Hz]", "omega_n^2/g [1/m]", "m_n/m_L"],
                           [[str(i + 1), f"{fn:.6g}", f"{k:.6g}", f"{mf:.5g}"] for i, (fn, k, mf) in
                            enumerate(zip(modes.frequency_hz, modes.kappa, modes.mass_fraction)) if i < 4]), ""]
    rows = []
    for s in scores:
        def peak(k):
            m = s.metrics.get(k)
            return f"{m.peak.mean:.4g} ({m.peak.min:.4g}–{m.peak.max:.4g})" if m else "—"
        counts = {"PASS": 0, "FAIL": 0, "N/A": 0}
        for v in s.verdicts:
            counts[v.verdict] += 1
        rows.append([f"[{s.frequency:g}]({fdir(s.frequency)}/report.html)", peak("mps"), peak("openfoam"),
                     f"~{s.paper['peak_force_n']:g}" if s.paper else "—",
                     _fmt(s.theory.amplitude) if s.theory else "—",
                     f"{counts['PASS']} / {counts['FAIL']} / {counts['N/A']}"])
    lines += ["## Peak lateral force [N] (mean and min–max over the scored cycles)", "",
              md_table(["f [Hz]", "MPS", "OpenFOAM", "paper", "linear theory (undamped)", "PASS / FAIL / N/A"], rows), ""]
    allv = [v for s in scores for v in s.verdicts]
    lines += ["## All verdicts", "", md_table(["f [Hz]", "pair", "metric", "value", "threshold", "verdict", "detail"],
                                              [[f"{v.frequency:g}", v.pair, v.metric, _fmt(v.value), _fmt(v.threshold),
                                                f"**{v.verdict}**", v.detail] for v in allv]), ""]
    if studies:
        lines += ["## Resolution studies", "", md_table(
            ["f [Hz]", "solver", "observed order", "GCI fine", "verdict"],
            [[f"{s['frequency_hz']:g}", s["solver"], _fmt(s["order"], ".2f"), f"{100 * s['gci_fine']:.2f} %",
              f"**{s['verdict']}**"] for s in studies]), ""]
    others = sibling_reports(out)
    if others:
        lines += ["## Other reports", "", *[f"* [{title}]({rel})" for title, rel in others], ""]
    lines += ["## Runs", "", md_table(PROV_HEAD, provenance_rows(runs)), ""]
    md = "\n".join(lines)
    (out / "index.md").write_text(md)
    (out / "index.html").write_text(md_to_html(md, out, "Sloshing validation sweep"))


def build(paths, out, freqs=None, config_path=None) -> dict:
    """Build every page; return the scores as a dictionary (also written to out/scores.json)."""
    from .config import load_toml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = collect(paths)
    thr = thresholds()
    case_cfg = load_toml(config_path) if config_path else None
    groups = score.group_runs(runs)
    if not runs and case_cfg is None:
        raise ConfigError(f"no run folders (forces.csv + config.toml) under {', '.join(map(str, paths))}; "
                          "give --config for a theory-and-paper-only report")
    if not runs and not freqs:
        from .reference import paper
        freqs = [row["frequency_hz"] for row in paper().get("peak", [])]
    want = sorted({round(f, 9) for f in (freqs or groups.keys())})
    scores, studies = [], []
    for f in want:
        fs, st = frequency_page(f, groups.get(f, {}), thr, out, case_cfg)
        scores.append(fs)
        studies += st
    sweep_page(scores, studies, out, runs, case_cfg)
    result = {"frequencies": [s.as_dict() for s in scores], "resolution_studies": studies,
              "counts": score.summary_counts(scores), "report": str(out / "index.html")}
    (out / "scores.json").write_text(json.dumps(result, indent=2, default=_json_default) + "\n")
    return result


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    raise TypeError(type(o))
