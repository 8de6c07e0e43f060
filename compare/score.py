"""Scoring: every pair among MPS, OpenFOAM, the paper's value and linear theory, per frequency,
with the thresholds of ``data/thresholds.toml``; and resolution studies (observed order, GCI).

Verdicts: PASS / FAIL against the threshold, N/A when a source is missing or the comparison is
outside its validity (linear theory near resonance), each with the numbers that made it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict, field
from functools import lru_cache

import numpy as np
from sloshcase.config import ConfigError, Shared, shared_from_dict

from . import metrics as M
from . import theory as th
from .convergence import grid_study
from .reference import paper_peak
from .runs import Run


#: Span of the start impulse, in excitation cycles: long enough to hold a solver's first steps,
#: short enough that the smooth force adds little (and that little is taken from the theory).
IMPULSE_CYCLES = 0.05
#: Search band for the free sloshing, relative to the linear f_1.
FREE_BAND = 0.10


@dataclass
class RunMetrics:
    """Metrics of one run over its scoring window (forces in N, phase in degrees)."""
    label: str
    solver: str
    frequency: float
    window: M.Window
    skip_s: float
    peak: M.CycleStats            # per-cycle max |Fx| after the low-pass
    peak_raw: M.CycleStats        # per-cycle max |Fx| of the raw history
    lowpass_hz: float
    double: dict | None           # first/second peak statistics (DoublePeaks.as_dict)
    rms: float
    harmonic_amplitudes: list     # first 5 harmonics of Fx [N] (free sloshing fitted jointly)
    phase_deg: float              # first harmonic of Fx relative to x_tank
    dominant_hz: float
    spike: tuple                  # (|Fx| max in the first 0.1 cycle [N], its time [s])
    impulse: float                # integral of Fx over the first IMPULSE_CYCLES cycles [N s]
    resolution: float | None
    free_hz: float | None = None  # free sloshing left by the start [Hz] (None: not separable)
    free_amplitude: float = 0.0   # its amplitude [N]
    fz_mean: float = math.nan     # mean Fz over the window [N] (must be -(liquid weight))

    def as_dict(self) -> dict:
        d = asdict(self)
        d["window"] = asdict(self.window)
        return d


def smoothed(t, y, cutoff_hz: float, skip_s: float) -> np.ndarray:
    """Low-pass of y from t = skip_s / 2 on (raw before): the start spike, kilonewtons in one step,
    would otherwise ring through the filter into the first cycles."""
    out = np.asarray(y, dtype=float).copy()
    m = np.asarray(t) >= 0.5 * skip_s
    if m.sum() > 10:
        out[m] = M.lowpass(np.asarray(t)[m], out[m], cutoff_hz)
    return out


def run_metrics(run: Run, thr: dict) -> RunMetrics:
    w = thr["window"]
    f = run.frequency
    win = M.steady_window(run.t, f, int(w["last_cycles"]), float(w["skip_s"]))
    cutoff = float(w["lowpass_harmonics"]) * f
    smooth = smoothed(run.t, run.fx, cutoff, float(w["skip_s"]))
    try:
        dp = M.double_peaks(run.t, smooth, win).as_dict()
    except ValueError:
        dp = None
    # Free sloshing left by the start (near f_1 of the linear theory), estimated over the whole
    # history after skip_s and fitted jointly so that it does not leak into the forced harmonics.
    f_free, a_free = None, 0.0
    try:
        f1 = float(theory_modes(run.config).frequency_hz[0])
        long = M.steady_window(run.t, f, 10 ** 6, float(w["skip_s"]))
        f_free, a_free = M.free_sloshing(run.t, run.fx, f, long, f1, band=FREE_BAND)
    except (KeyError, ValueError):
        pass
    _, amps, _ = M.harmonics(run.t, run.fx, f, win, 5, nuisance=(f_free,) if f_free else ())
    return RunMetrics(
        label=run.label, solver=run.solver, frequency=f, window=win, skip_s=float(w["skip_s"]),
        peak=M.cycle_maxima(run.t, smooth, win), peak_raw=M.cycle_maxima(run.t, run.fx, win),
        lowpass_hz=cutoff, double=dp, rms=M.rms(run.t, run.fx, win),
        harmonic_amplitudes=[float(a) for a in amps],
        phase_deg=math.degrees(M.phase_relative(run.t, run.fx, run.x_tank, f, win)),
        dominant_hz=M.dominant_frequency(run.t, run.fx, win),
        spike=M.start_spike(run.t, run.fx, f),
        impulse=M.start_impulse(run.t, run.fx, IMPULSE_CYCLES / f), resolution=run.resolution,
        free_hz=f_free, free_amplitude=a_free, fz_mean=_window_mean(run.t, run.fz, win))


def _window_mean(t, y, win: M.Window) -> float:
    tw, yw = M.window_samples(t, y, win)
    return float(np.trapezoid(yw, tw) / (tw[-1] - tw[0]))


@lru_cache(maxsize=32)
def _cylinder_modes(radius, fill, rho, g):
    return th.cylinder_theory(radius, fill, 6, rho, g).modes


def case_of(config: dict | Shared) -> Shared:
    """The typed shared sections ([tank], [motion], [fluid], [time]) of a run's or case's config:
    read and validated by sloshcase, the one place their defaults live."""
    return config if isinstance(config, Shared) else shared_from_dict(config)


def theory_modes(config: dict | Shared) -> th.Modes:
    """Converged modes (per metre) of the tank in a run's or case's config."""
    c = case_of(config)
    t, rho, g = c.tank, c.fluid.rho, c.fluid.g
    if t.shape == "box":
        return th.box_modes(t.width, t.fill * t.height, 6, rho, g)
    return _cylinder_modes(t.radius, t.fill, rho, g)


@dataclass
class TheoryPoint:
    """Linear theory at one frequency: |F| [N] (inf at an exact resonance), phase [deg] relative
    to the tank displacement, detuning |f/f_1 - 1|, f_1 [Hz]; impulse [N s]: integral of Fx over
    the first IMPULSE_CYCLES cycles of an impulsive start (the frozen-surface impulse
    -m_0 A omega L plus the smooth force), None for a ramped start."""
    frequency: float
    amplitude: float
    phase_deg: float
    detuning: float
    f1: float
    impulse: float | None = None
    weight: float | None = None   # liquid weight m_L g L [N] (mean Fz must be -weight)

    def as_dict(self):
        return asdict(self)


def theory_point(config: dict | Shared, frequency: float) -> TheoryPoint:
    c = case_of(config)
    if c.motion.kind != "sine" or c.motion.phase != 0.0:
        raise ConfigError(f"linear theory's steady force amplitude at f = {frequency:g} Hz needs a sine of phase 0 "
                          f"(this case has motion.kind = {c.motion.kind!r}, phase = {c.motion.phase:g}); "
                          "for any other motion use compare.theory.motion_force_history (the force history)")
    modes = theory_modes(c)
    length, amp = c.tank.length, c.motion.amplitude
    a = float(th.force_amplitude(modes, frequency, amp, length)[0])
    ph = math.degrees(float(th.force_phase(modes, frequency)[0]))
    f1 = float(modes.frequency_hz[0])
    impulse = None
    if c.motion.ramp_time <= 0.0:
        span = IMPULSE_CYCLES / frequency
        tt = np.linspace(0.0, span, 2001)
        try:
            ft, _ = th.force_history(modes, tt, amp, frequency, length)
            w = 2 * math.pi * frequency
            impulse = -modes.impulsive_mass * amp * w * length + float(np.trapezoid(ft, tt))
        except ValueError:   # exact resonance
            impulse = None
    return TheoryPoint(frequency, a, ph, abs(frequency / f1 - 1.0), f1, impulse,
                       modes.liquid_mass * length * c.fluid.g)


@dataclass
class Verdict:
    """One pairwise comparison: ``a`` vs ``b`` on ``metric``; value and threshold in the metric's
    unit; verdict PASS / FAIL / N/A; detail: the numbers compared, or why N/A."""
    frequency: float
    pair: str
    metric: str
    value: float | None
    threshold: float | None
    verdict: str
    detail: str

    def as_dict(self):
        return asdict(self)


def _check(freq, pair, metric, value, threshold, detail, larger_is_better=False):
    ok = value >= threshold if larger_is_better else value <= threshold
    return Verdict(freq, pair, metric, float(value), float(threshold), "PASS" if ok else "FAIL", detail)


def _na(freq, pair, metric, why):
    return Verdict(freq, pair, metric, None, None, "N/A", why)


def _phase_diff(a_deg, b_deg):
    return abs(math.degrees(M.wrap(math.radians(a_deg - b_deg))))


@dataclass
class FrequencyScore:
    """All scores at one frequency; sources that were missing are listed in ``missing``."""
    frequency: float
    metrics: dict = field(default_factory=dict)      # label -> RunMetrics
    paper: dict | None = None
    theory: TheoryPoint | None = None
    verdicts: list = field(default_factory=list)
    missing: list = field(default_factory=list)

    def as_dict(self):
        return {"frequency_hz": self.frequency,
                "metrics": {k: v.as_dict() for k, v in self.metrics.items()},
                "paper": self.paper, "theory": self.theory.as_dict() if self.theory else None,
                "verdicts": [v.as_dict() for v in self.verdicts], "missing": self.missing}


def score_frequency(frequency: float, runs: dict, thr: dict, config: dict | None = None) -> FrequencyScore:
    """Score the sources at one frequency.  ``runs``: {'mps': Run, 'openfoam': Run} (either may be
    absent); ``config``: a case config for the theory when no run gives one."""
    fs = FrequencyScore(frequency)
    for key in ("mps", "openfoam"):
        if key in runs:
            fs.metrics[key] = run_metrics(runs[key], thr)
        else:
            fs.missing.append({"mps": "MPS", "openfoam": "OpenFOAM"}[key])
    cfg = next((r.config for r in runs.values()), None) or config   # the runs' own tank first
    fs.paper = paper_peak(frequency)
    if fs.paper is None:
        fs.missing.append("paper")
    if cfg is not None:
        fs.theory = theory_point(cfg, frequency)
    f = frequency
    tm, tp, tt, tpt = (thr["pair"]["mps_openfoam"], thr["pair"]["solver_paper"],
                       thr["pair"]["solver_theory"], thr["pair"]["paper_theory"])
    mps, foam = fs.metrics.get("mps"), fs.metrics.get("openfoam")
    # MPS vs OpenFOAM
    pair = "MPS vs OpenFOAM"
    diff = config_differences(runs["mps"].config, runs["openfoam"].config) if (mps and foam) else []
    if diff:
        fs.verdicts.append(_na(f, pair, "all", "the two runs are not the same case: " + "; ".join(diff)))
    elif mps and foam:
        a, b = runs["mps"], runs["openfoam"]
        fs.verdicts.append(_check(f, pair, "peak_rel", M.relative_difference(mps.peak.mean, foam.peak.mean),
                                  tm["peak_rel"], f"{mps.peak.mean:.4g} N vs {foam.peak.mean:.4g} N"))
        fs.verdicts.append(_check(f, pair, "harmonic_rel",
                                  M.relative_difference(mps.harmonic_amplitudes[0], foam.harmonic_amplitudes[0]),
                                  tm["harmonic_rel"],
                                  f"{mps.harmonic_amplitudes[0]:.4g} N vs {foam.harmonic_amplitudes[0]:.4g} N"))
        fs.verdicts.append(_check(f, pair, "phase_deg", _phase_diff(mps.phase_deg, foam.phase_deg),
                                  tm["phase_deg"], f"{mps.phase_deg:.1f} deg vs {foam.phase_deg:.1f} deg"))
        win = M.Window(max(mps.window.t0, foam.window.t0), min(mps.window.t1, foam.window.t1),
                       min(mps.window.cycles, foam.window.cycles), f)
        grid = M.common_grid(a.t, b.t, win)
        ya, yb = M.on_grid(a.t, a.fx, grid), M.on_grid(b.t, b.fx, grid)
        c0, _, _ = M.cross_correlation(ya, yb)
        fs.verdicts.append(_check(f, pair, "xcorr", c0, tm["xcorr"], "zero lag, common window",
                                  larger_is_better=True))
        fs.verdicts.append(_check(f, pair, "l2_rel", M.relative_l2(ya, yb), tm["l2_rel"],
                                  "OpenFOAM as reference, common window"))
    else:
        fs.verdicts.append(_na(f, pair, "all", "needs both solvers"))
    # Solvers vs paper
    for key, m in (("mps", mps), ("openfoam", foam)):
        pair = f"{'MPS' if key == 'mps' else 'OpenFOAM'} vs paper"
        if m and fs.paper:
            p = float(fs.paper["peak_force_n"])
            fs.verdicts.append(_check(f, pair, "peak_rel", M.relative_difference(m.peak.mean, p),
                                      tp["peak_rel"], f"{m.peak.mean:.4g} N (spread {100 * m.peak.spread:.0f} %) vs ~{p:g} N"))
            want = fs.paper.get("double_peak")
            if want and m.double is not None:
                share = float(m.double["double_fraction"])
                lo, hi = {"none": (0.0, tp["double_share_none_max"]), "all": (tp["double_share_all_min"], 1.0),
                          "some": tuple(tp["double_share_some"])}[want]
                ok = lo <= share <= hi
                fs.verdicts.append(Verdict(f, pair, "double_share", share, None, "PASS" if ok else "FAIL",
                                           f"{share:.2f} of {m.double['n_lobes']} lobes double-peaked; paper: "
                                           f"'{fs.paper.get('shape')}' -> [{lo:g}, {hi:g}]"))
        else:
            fs.verdicts.append(_na(f, pair, "peak_rel", "source missing"))
    # Solvers vs theory
    for key, m in (("mps", mps), ("openfoam", foam)):
        pair = f"{'MPS' if key == 'mps' else 'OpenFOAM'} vs theory"
        if m and fs.theory:
            if fs.theory.detuning <= tt["applicable_if_detuning_above"]:
                why = (f"|f/f_1 - 1| = {fs.theory.detuning:.3f} <= {tt['applicable_if_detuning_above']}: "
                       "near resonance, undamped steady linear theory not applicable")
                fs.verdicts.append(_na(f, pair, "harmonic_rel", why))
                continue
            fs.verdicts.append(_check(f, pair, "harmonic_rel",
                                      M.relative_difference(m.harmonic_amplitudes[0], fs.theory.amplitude),
                                      tt["harmonic_rel"],
                                      f"{m.harmonic_amplitudes[0]:.4g} N vs {fs.theory.amplitude:.4g} N"))
            fs.verdicts.append(_check(f, pair, "phase_deg", _phase_diff(m.phase_deg, fs.theory.phase_deg),
                                      tt["phase_deg"], f"{m.phase_deg:.1f} deg vs {fs.theory.phase_deg:.0f} deg"))
        else:
            fs.verdicts.append(_na(f, pair, "harmonic_rel", "source missing"))
    # Weight: over whole cycles the mean vertical force is -(liquid weight) whatever the sloshing
    # (the liquid's vertical momentum stays bounded); a leak, a blow-up or a wrong force fails it.
    for key, m in (("mps", mps), ("openfoam", foam)):
        pair = f"{'MPS' if key == 'mps' else 'OpenFOAM'} vs theory"
        if m and fs.theory and fs.theory.weight:
            fs.verdicts.append(_check(f, pair, "weight_rel", abs(m.fz_mean + fs.theory.weight) / fs.theory.weight,
                                      thr["sanity"]["weight_rel"],
                                      f"mean Fz {m.fz_mean:.4g} N vs -{fs.theory.weight:.4g} N (liquid weight)"))
    # Start impulse: the flow at t = 0+ is exactly linear (frozen surface), at any frequency.
    for key, m in (("mps", mps), ("openfoam", foam)):
        pair = f"{'MPS' if key == 'mps' else 'OpenFOAM'} vs theory"
        if m and fs.theory and fs.theory.impulse is not None:
            fs.verdicts.append(_check(f, pair, "impulse_rel", M.relative_difference(m.impulse, fs.theory.impulse),
                                      tt["impulse_rel"], f"start impulse over {IMPULSE_CYCLES:g} cycle: "
                                      f"{m.impulse:.4g} N s vs {fs.theory.impulse:.4g} N s"))
    # Paper vs theory
    pair = "paper vs theory"
    if fs.paper and fs.theory:
        if fs.theory.detuning <= tpt["applicable_if_detuning_above"]:
            fs.verdicts.append(_na(f, pair, "peak_rel",
                                   f"|f/f_1 - 1| = {fs.theory.detuning:.3f}: near resonance"))
        else:
            p = float(fs.paper["peak_force_n"])
            fs.verdicts.append(_check(f, pair, "peak_rel", M.relative_difference(p, fs.theory.amplitude),
                                      tpt["peak_rel"], f"~{p:g} N vs {fs.theory.amplitude:.4g} N"))
    else:
        fs.verdicts.append(_na(f, pair, "peak_rel", "source missing"))
    return fs


#: Keys both solvers must share for their histories to be compared.
SHARED_KEYS = {"tank": ("shape", "radius", "length", "width", "height", "fill"),
               "motion": ("amplitude", "frequency", "ramp_time"), "fluid": ("rho", "nu", "g")}


def config_differences(a: dict | Shared, b: dict | Shared) -> list[str]:
    """'section.key a vs b' for every shared case key on which two run configs differ (typed: a
    key one file leaves out has its one default)."""
    a, b = case_of(a).to_dict(), case_of(b).to_dict()
    out = []
    for sec, keys in SHARED_KEYS.items():
        for k in keys:
            va, vb = a[sec][k], b[sec][k]
            same = math.isclose(float(va), float(vb), rel_tol=1e-9) if isinstance(va, (int, float)) \
                and isinstance(vb, (int, float)) else va == vb
            if not same:
                out.append(f"{sec}.{k} {va!r} vs {vb!r}")
    return out


def resolution_study(runs: list[Run], thr: dict) -> dict:
    """Observed order and GCI of the mean per-cycle peak force over three resolutions of one solver."""
    if len(runs) != 3:
        raise ValueError(f"a resolution study needs three runs, got {len(runs)}")
    hs = [r.resolution for r in runs]
    if any(h is None for h in hs):
        raise ValueError("every run of a resolution study must state its resolution")
    peaks = [run_metrics(r, thr).peak.mean for r in runs]
    gs = grid_study(hs, peaks)
    ok = gs.gci_fine <= float(thr["convergence"]["gci_fine_max"])
    return {"solver": runs[0].label, "frequency_hz": runs[0].frequency, "quantity": "mean per-cycle peak |Fx| [N]",
            **gs.as_dict(), "verdict": "PASS" if ok else "FAIL",
            "threshold_gci_fine": float(thr["convergence"]["gci_fine_max"])}


def group_runs(runs: list[Run]) -> dict:
    """{frequency: {solver: [runs, finest first]}}."""
    out: dict = {}
    for r in runs:
        f = round(r.frequency, 9)
        out.setdefault(f, {}).setdefault(r.solver, []).append(r)
    for by in out.values():
        for lst in by.values():
            lst.sort(key=lambda r: (r.resolution if r.resolution is not None else math.inf))
    return dict(sorted(out.items()))


def summary_counts(scores: list[FrequencyScore]) -> dict:
    c = {"PASS": 0, "FAIL": 0, "N/A": 0}
    for s in scores:
        for v in s.verdicts:
            c[v.verdict] += 1
    return c


def peaks_table(scores):
    """Rows (f, source, mean, min, max) for the sweep figure and table."""
    rows = []
    for s in scores:
        for k, m in s.metrics.items():
            rows.append((s.frequency, m.label, m.peak.mean, m.peak.min, m.peak.max))
        if s.paper:
            rows.append((s.frequency, "paper", float(s.paper["peak_force_n"]), np.nan, np.nan))
        if s.theory:
            rows.append((s.frequency, "theory", s.theory.amplitude, np.nan, np.nan))
    return rows
