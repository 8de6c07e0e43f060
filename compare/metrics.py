"""Agreement metrics: pure functions of force histories (the ``forces.csv`` schema, SPEC 6).

Arrays in, numbers out; no file access.  Times in s, forces in N, frequencies in Hz.

Start-up (SPEC 2): the impulsive start gives a spike and free sloshing near f_1, which water damps
slowly, so statistics are taken over a *steady window* -- the last N whole excitation cycles, never
closer to t = 0 than ``skip_s`` -- and per-cycle peaks are given as mean and spread over the cycles.
Cycles are aligned on the tank motion x = A sin(2 pi f t): cycle k is [k/f, (k+1)/f).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict, field

import numpy as np


@dataclass(frozen=True)
class Window:
    """Scoring window [t0, t1] [s] holding ``cycles`` whole excitation cycles of ``frequency`` [Hz]."""
    t0: float
    t1: float
    cycles: int
    frequency: float

    def mask(self, t: np.ndarray) -> np.ndarray:
        return (t >= self.t0 - 1e-12) & (t <= self.t1 + 1e-12)


def steady_window(t, frequency: float, last_cycles: int = 5, skip_s: float = 1.0,
                  t_end: float | None = None) -> Window:
    """The last ``last_cycles`` whole cycles ending at or before ``t_end`` (default: end of data),
    starting no earlier than ``skip_s``; fewer cycles when the history is short (>= 1 required)."""
    t = np.asarray(t, dtype=float)
    if frequency <= 0:
        raise ValueError(f"frequency must be > 0 Hz, got {frequency!r}")
    end = float(t[-1]) if t_end is None else min(float(t_end), float(t[-1]))
    period = 1.0 / frequency
    k_end = math.floor(end * frequency + 1e-9)            # last whole cycle boundary
    k_start_min = math.ceil(max(skip_s, float(t[0])) * frequency - 1e-9)
    n = min(last_cycles, k_end - k_start_min)
    if n < 1:
        raise ValueError(f"history [{t[0]:g}, {end:g}] s holds no whole cycle of {frequency:g} Hz "
                         f"after skipping {skip_s:g} s")
    return Window(t0=(k_end - n) * period, t1=k_end * period, cycles=n, frequency=frequency)


def uniform(t, y, dt: float | None = None):
    """(t_u, y_u) on a uniform grid over [t0, t_end] (linear interpolation) at ``dt`` (default: the
    median sampling interval).  Adaptive-time-step solvers (OpenFOAM) write non-uniform histories."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    dt = float(np.median(np.diff(t))) if dt is None else dt
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    tu = t[0] + dt * np.arange(n)
    return tu, np.interp(tu, t, y)


def is_uniform(t, rtol: float = 1e-3) -> bool:
    d = np.diff(np.asarray(t, dtype=float))
    return bool(np.all(np.abs(d - d.mean()) <= rtol * d.mean()))


def lowpass(t, y, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass (filtfilt) of a uniformly sampled history.

    Used to take peaks of noisy particle forces; the cutoff is stated wherever it is used."""
    from scipy.signal import butter, sosfiltfilt

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if not is_uniform(t):      # filter on a uniform grid, return at the original samples
        tu, yu = uniform(t, y)
        return np.interp(t, tu, lowpass(tu, yu, cutoff_hz, order))
    dt = float(np.median(np.diff(t)))
    nyq = 0.5 / dt
    if cutoff_hz >= nyq:
        return y.copy()
    sos = butter(order, cutoff_hz / nyq, output="sos")
    return sosfiltfilt(sos, y)


@dataclass(frozen=True)
class CycleStats:
    """Per-cycle maxima of |y| over a window: values [N], their mean, std, min, max, and the spread
    (max - min) / mean; ``times`` [s] of the maxima."""
    values: list
    times: list
    mean: float
    std: float
    min: float
    max: float
    spread: float

    def as_dict(self) -> dict:
        return asdict(self)


def cycle_maxima(t, y, window: Window) -> CycleStats:
    """Maximum of |y| in each excitation cycle of the window (the 'peak lateral force' per cycle)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    period = 1.0 / window.frequency
    vals, times = [], []
    for k in range(window.cycles):
        a = window.t0 + k * period
        m = (t >= a - 1e-12) & (t < a + period - 1e-12)
        if not np.any(m):
            raise ValueError(f"no samples in cycle [{a:g}, {a + period:g}) s")
        i = np.argmax(np.abs(y[m]))
        vals.append(float(np.abs(y[m][i])))
        times.append(float(t[m][i]))
    v = np.array(vals)
    mean = float(v.mean())
    return CycleStats(vals, times, mean, float(v.std()), float(v.min()), float(v.max()),
                      float((v.max() - v.min()) / mean) if mean > 0 else 0.0)


@dataclass(frozen=True)
class Lobe:
    """One same-sign lobe of the force: [t_start, t_end] [s], sign +1/-1, its local peaks (times [s]
    and |values| [N], in time order) that stand out by at least the prominence."""
    t_start: float
    t_end: float
    sign: int
    peak_times: list
    peak_values: list

    @property
    def first(self) -> float:
        return self.peak_values[0]

    @property
    def second(self) -> float | None:
        return self.peak_values[1] if len(self.peak_values) > 1 else None


@dataclass(frozen=True)
class DoublePeaks:
    """First and second peak per lobe (the double peak of the paper at 1.1-1.3 Hz).

    first_mean / second_mean [N]: means over lobes (second over the lobes that have one);
    double_fraction: share of lobes with a second peak; ratio_mean: mean second/first."""
    lobes: list = field(repr=False)
    first_mean: float
    first_std: float
    second_mean: float | None
    second_std: float | None
    double_fraction: float
    ratio_mean: float | None

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("lobes")
        d["n_lobes"] = len(self.lobes)
        return d


def lobes(t, y, window: Window, hysteresis: float = 0.1, prominence: float = 0.1) -> list[Lobe]:
    """Split the window into same-sign lobes and find the local peaks of |y| in each.

    A lobe starts when y crosses +h (or -h) and ends at the next opposite crossing, with
    h = hysteresis x max|y| (robust against noise around zero).  Local maxima of |y| in a lobe count
    as peaks when their prominence is >= prominence x the lobe maximum.  Lobes cut by the window
    edges are dropped."""
    from scipy.signal import find_peaks

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    m = window.mask(t)
    tw, yw = t[m], y[m]
    if len(yw) < 3:
        return []
    h = hysteresis * float(np.max(np.abs(yw)))
    state = np.zeros(len(yw), dtype=int)
    s = 0
    for i, v in enumerate(yw):
        if v > h:
            s = 1
        elif v < -h:
            s = -1
        state[i] = s
    change = np.nonzero(np.diff(state) != 0)[0] + 1
    bounds = [0, *change.tolist(), len(yw)]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        sg = int(state[a])
        if sg == 0 or a == 0 or b == len(yw):
            continue   # before the first crossing, or cut by the window
        # Extend the lobe back to the actual zero crossing so the rise is inside it.
        a0 = a
        while a0 > 0 and sg * yw[a0 - 1] > 0:
            a0 -= 1
        seg = sg * yw[a0:b]
        top = float(seg.max())
        idx, _ = find_peaks(np.concatenate([[-np.inf], seg, [-np.inf]]), prominence=prominence * top)
        idx = idx - 1
        out.append(Lobe(float(tw[a0]), float(tw[b - 1]), sg,
                        [float(tw[a0 + i]) for i in idx], [float(seg[i]) for i in idx]))
    return out


def double_peaks(t, y, window: Window, hysteresis: float = 0.1, prominence: float = 0.1) -> DoublePeaks:
    """First and second peak statistics per lobe (see ``lobes``)."""
    ls = [lb for lb in lobes(t, y, window, hysteresis, prominence) if lb.peak_values]
    if not ls:
        raise ValueError("no complete force lobe in the window")
    first = np.array([lb.first for lb in ls])
    seconds = [lb for lb in ls if lb.second is not None]
    sec = np.array([lb.second for lb in seconds]) if seconds else None
    ratio = np.array([lb.second / lb.first for lb in seconds]) if seconds else None
    return DoublePeaks(ls, float(first.mean()), float(first.std()),
                       float(sec.mean()) if sec is not None else None,
                       float(sec.std()) if sec is not None else None,
                       len(seconds) / len(ls),
                       float(ratio.mean()) if ratio is not None else None)


def window_samples(t, y, window: Window):
    """Samples of y strictly inside the window plus values interpolated at exactly t0 and t1, so
    that integrals over the window cover whole cycles whatever the sampling."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if window.t0 < t[0] - 1e-9 or window.t1 > t[-1] + 1e-9:
        raise ValueError(f"window [{window.t0:g}, {window.t1:g}] s outside the history")
    inside = (t > window.t0 + 1e-12) & (t < window.t1 - 1e-12)
    ends = np.interp([window.t0, window.t1], t, y)
    return (np.concatenate([[window.t0], t[inside], [window.t1]]),
            np.concatenate([[ends[0]], y[inside], [ends[1]]]))


def rms(t, y, window: Window) -> float:
    """Root mean square [N] of y over the window (time-weighted, trapezoidal)."""
    tw, yw = window_samples(t, y, window)
    return float(math.sqrt(np.trapezoid(yw * yw, tw) / (tw[-1] - tw[0])))


def harmonics(t, y, frequency: float, window: Window, n: int = 5, nuisance=()):
    """Least-squares fit y ~ c0 + sum_k a_k sin(2 pi k f t + phi_k), k = 1..n, over the window.

    Returns (mean, amplitudes [n], phases [n] in rad).  Over whole cycles this is the Fourier series
    of the window; with x = A sin(2 pi f t) the phase phi_1 is relative to the tank displacement.
    ``nuisance``: other frequencies [Hz] fitted jointly and discarded -- the free sloshing left by
    the start, which a short window does not separate from the forced response by itself."""
    tw, yw = window_samples(t, y, window)
    cols = [np.ones_like(tw)]
    for k in range(1, n + 1):
        w = 2.0 * math.pi * k * frequency
        cols += [np.sin(w * tw), np.cos(w * tw)]
    for fz in nuisance:
        w = 2.0 * math.pi * fz
        cols += [np.sin(w * tw), np.cos(w * tw)]
    # Trapezoidal weights: the normal equations become the window's Fourier integrals.
    wt = np.zeros_like(tw)
    dtw = np.diff(tw)
    wt[:-1] += dtw / 2
    wt[1:] += dtw / 2
    sq = np.sqrt(wt)
    coef, *_ = np.linalg.lstsq(np.column_stack(cols) * sq[:, None], yw * sq, rcond=None)
    s, c = coef[1:2 * n + 1:2], coef[2:2 * n + 2:2]
    return float(coef[0]), np.hypot(s, c), np.arctan2(c, s)


def free_sloshing(t, y, frequency: float, window: Window, f_guess: float, band: float = 0.1,
                  n: int = 5):
    """Frequency [Hz] and amplitude [N] of the free (transient) sloshing in y, by variable
    projection: the tone frequency f0 in f_guess (1 +- band) that, fitted jointly with the forced
    harmonics k f (k <= n) by least squares over the window, leaves the smallest residual.
    Returns (None, 0.0) when it cannot be told from a forced harmonic (closer than one frequency
    bin, 1/T, to some k f).  Use a long window (many beats); the amplitude is the window's mean."""
    from scipy.optimize import minimize_scalar

    tw, yw = window_samples(t, y, window)
    span = tw[-1] - tw[0]
    base = [np.ones_like(tw)]
    for k in range(1, n + 1):
        w = 2.0 * math.pi * k * frequency
        base += [np.sin(w * tw), np.cos(w * tw)]
    base = np.column_stack(base)

    def fit(fz):
        w = 2.0 * math.pi * fz
        a = np.column_stack([base, np.sin(w * tw), np.cos(w * tw)])
        coef, *_ = np.linalg.lstsq(a, yw, rcond=None)
        return float(np.sum((yw - a @ coef) ** 2)), coef

    lo, hi = f_guess * (1 - band), f_guess * (1 + band)
    grid = np.arange(lo, hi, 1.0 / (8.0 * span))
    if len(grid) < 2:
        return None, 0.0
    k = int(np.argmin([fit(g)[0] for g in grid]))
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda fz: fit(fz)[0], bounds=(max(lo, grid[k] - step), min(hi, grid[k] + step)),
                          method="bounded", options={"xatol": 1e-7})
    f0 = float(res.x)
    if min(abs(f0 - j * frequency) for j in range(1, n + 1)) < 1.0 / span:
        return None, 0.0
    if f0 - lo < step or hi - f0 < step:      # at the edge of the band: no peak inside it
        return None, 0.0
    coef = fit(f0)[1]
    return f0, float(np.hypot(coef[-2], coef[-1]))


def phase_relative(t, y, x, frequency: float, window: Window) -> float:
    """Phase [rad] of the first harmonic of y relative to that of x (e.g. the tank motion),
    wrapped to (-pi, pi]; y ~ |y1| sin(w t + phi_x + phase)."""
    _, _, py = harmonics(t, y, frequency, window, 1)
    _, _, px = harmonics(t, x, frequency, window, 1)
    return wrap(float(py[0] - px[0]))


def wrap(angle: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def dominant_frequency(t, y, window: Window | None = None, f_min: float = 0.0) -> float:
    """Frequency [Hz] of the largest spectral peak of y (mean removed) above ``f_min``.

    FFT of the (Hann-windowed) samples for the coarse peak, refined by maximising |DFT(f)|
    (a single-tone least-squares fit) within one bin: exact for a pure tone, independent of the
    window length's resolution 1/T."""
    from scipy.optimize import minimize_scalar

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if window is not None:
        m = window.mask(t)
        t, y = t[m], y[m]
    if not is_uniform(t):
        t, y = uniform(t, y)
    y = y - y.mean()
    dt = float(np.median(np.diff(t)))
    n = len(y)
    hann = np.hanning(n)
    spec = np.abs(np.fft.rfft(y * hann))
    freqs = np.fft.rfftfreq(n, dt)
    ok = freqs > f_min
    k = int(np.argmax(np.where(ok, spec, -1.0)))
    df = freqs[1]

    def neg(f):
        e = np.exp(-2j * math.pi * f * t)
        return -abs(np.sum(y * hann * e))

    lo, hi = max(freqs[k] - df, f_min + 1e-12, 1e-12), freqs[k] + df
    res = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9 * hi})
    return float(res.x)


def spectrum(t, y, window: Window | None = None):
    """One-sided amplitude spectrum (frequencies [Hz], amplitudes [N]) of y (mean removed),
    Hann window with amplitude correction (a pure tone of amplitude a reads ~a at its bin)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if window is not None:
        m = window.mask(t)
        t, y = t[m], y[m]
    if not is_uniform(t):
        t, y = uniform(t, y)
    y = y - y.mean()
    dt = float(np.median(np.diff(t)))
    hann = np.hanning(len(y))
    amp = 2.0 * np.abs(np.fft.rfft(y * hann)) / hann.sum()
    return np.fft.rfftfreq(len(y), dt), amp


def common_grid(t_a, t_b, window: Window) -> np.ndarray:
    """Uniform time grid over the window at the coarser of the two sampling intervals."""
    dt = max(float(np.median(np.diff(t_a))), float(np.median(np.diff(t_b))))
    n = int(round((window.t1 - window.t0) / dt)) + 1
    return np.linspace(window.t0, window.t1, n)


def on_grid(t, y, grid) -> np.ndarray:
    """Linear interpolation of y(t) on ``grid`` (which must lie within [t0, t_end])."""
    t = np.asarray(t, dtype=float)
    if grid[0] < t[0] - 1e-9 or grid[-1] > t[-1] + 1e-9:
        raise ValueError(f"grid [{grid[0]:g}, {grid[-1]:g}] s outside the history [{t[0]:g}, {t[-1]:g}] s")
    return np.interp(grid, t, np.asarray(y, dtype=float))


def cross_correlation(a, b, max_lag: int = 0):
    """Normalised cross-correlation sum a_i b_{i+l} / sqrt(sum a^2 sum b^2) of two equally sampled
    series, mean not removed (a force oscillates about 0).  Returns (value at lag 0, best value
    over |lag| <= max_lag samples, that lag in samples; positive lag: b lags a)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"series of different lengths {a.shape} and {b.shape}")
    norm = math.sqrt(float(np.dot(a, a)) * float(np.dot(b, b)))
    if norm == 0:
        return 0.0, 0.0, 0
    best, best_lag = -math.inf, 0
    for lag in range(-max_lag, max_lag + 1):
        if lag >= 0:
            v = float(np.dot(a[: len(a) - lag], b[lag:]))
        else:
            v = float(np.dot(a[-lag:], b[: len(b) + lag]))
        if v > best:
            best, best_lag = v, lag
    return float(np.dot(a, b)) / norm, best / norm, best_lag


def relative_l2(a, b) -> float:
    """||a - b|| / ||b|| of two equally sampled series (b is the reference)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    nb = float(np.linalg.norm(b))
    if nb == 0:
        raise ValueError("reference series is identically zero")
    return float(np.linalg.norm(a - b)) / nb


def relative_difference(a: float, b: float) -> float:
    """|a - b| / |b| (b is the reference)."""
    if b == 0:
        raise ValueError("reference value is zero")
    return abs(a - b) / abs(b)


def start_spike(t, y, frequency: float, span_cycles: float = 0.1):
    """Largest |y| [N] and its time [s] in the first ``span_cycles`` cycles: the start-up spike,
    shown separately from the steady statistics."""
    t = np.asarray(t, dtype=float)
    m = t <= t[0] + span_cycles / frequency
    i = int(np.argmax(np.abs(np.asarray(y, dtype=float)[m])))
    return float(np.abs(y[m][i])), float(t[m][i])


def start_impulse(t, y, span_s: float) -> float:
    """Impulse [N s] of y over the first ``span_s`` seconds, sum y_i (t_i - t_{i-1}) with t_{-1} = 0:
    each written force is taken to act over the step that ends at its time (what a solver's
    first-step spike means).  The impulsive start's impulse is independent of the time step."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    m = t <= span_s
    tt = np.concatenate([[0.0], t[m]])
    return float(np.sum(y[m] * np.diff(tt)))


@dataclass(frozen=True)
class FreeDecay:
    """Free oscillation of a record after t0: ``frequency`` [Hz], the refined spectral peak near the
    guess (the damped frequency, what a record shows: for a decaying tone the peak sits at w_d);
    ``damping_ratio`` zeta and ``amplitude`` [N] at t0 from a straight-line fit of ln |extremum| of
    each half cycle against its time, ln a - zeta w t'; ``natural`` = frequency / sqrt(1 - zeta^2);
    ``crossings``: the frequency from the mean period between upward zero crossings (a check that
    needs no spectrum); ``early``: the frequency from the first four half cycles alone (where the
    amplitude is largest: a solver whose frequency drifts as the motion dies out shows it here);
    ``half_cycles`` used by the envelope fit; ``cycles`` in the window."""
    frequency: float
    natural: float
    damping_ratio: float
    amplitude: float
    crossings: float | None
    early: float | None
    half_cycles: int
    t0: float
    t1: float
    cycles: float

    def as_dict(self) -> dict:
        return asdict(self)


def free_decay(t, y, t0: float, f_guess: float, t1: float | None = None) -> FreeDecay:
    """Frequency, damping and amplitude of the free oscillation in y over [t0, t1] (default: to the
    end), e.g. the force of a tank that has stopped (``motion.stop_time``).

    y is low-passed at 2.5 f_guess (zero-phase, so no frequency shift; against particle noise), its
    mean removed.  The frequency is the spectral peak within f_guess (1 +- 0.5)
    (``dominant_frequency``), which other modes do not bias once they are a few bins away (the
    second mode of the half-full cylinder is at 1.85 f_1).  The envelope is the largest |y| of each
    half cycle between zero crossings; higher modes ripple it, and the fit over all half cycles
    averages that out (checked on linear theory in the tests)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t1 = float(t[-1]) if t1 is None else float(t1)
    if not is_uniform(t):
        t, y = uniform(t, y)
    yl = lowpass(t, y, 2.5 * f_guess)
    sel = (t >= t0) & (t <= t1)
    tw, yw = t[sel] - t0, yl[sel]
    if tw.size < 20 or tw[-1] * f_guess < 2.0:
        raise ValueError(f"free_decay: need at least 2 periods of 1/{f_guess:g} s after t0 = {t0:g} s")
    yw = yw - yw.mean()
    f = dominant_frequency(tw, yw, None, f_min=0.5 * f_guess)
    if not (0.5 * f_guess < f < 1.5 * f_guess):
        raise ValueError(f"free_decay: no spectral peak within {0.5 * f_guess:g}-{1.5 * f_guess:g} Hz")
    sgn = np.signbit(yw)
    cross = np.flatnonzero(sgn[:-1] != sgn[1:]) + 1  # first sample after each zero crossing
    tp, ap = [], []
    for a, b in zip(cross[:-1], cross[1:]):
        k = a + int(np.argmax(np.abs(yw[a:b])))
        tp.append(tw[k])
        ap.append(abs(yw[k]))
    if len(tp) < 3:
        raise ValueError("free_decay: fewer than 3 half cycles in the window")
    zc = tw[cross - 1] - yw[cross - 1] * (tw[cross] - tw[cross - 1]) / (yw[cross] - yw[cross - 1])
    early = float(2.0 / (zc[4] - zc[0])) if len(zc) >= 5 else None
    slope, icept = np.polyfit(tp, np.log(ap), 1)
    zeta = float(-slope / (2 * math.pi * f))
    up = np.flatnonzero((yw[:-1] < 0) & (yw[1:] >= 0))
    tc = tw[up] - yw[up] * (tw[up + 1] - tw[up]) / (yw[up + 1] - yw[up])
    crossings = float((len(tc) - 1) / (tc[-1] - tc[0])) if len(tc) >= 3 else None
    return FreeDecay(frequency=float(f), natural=float(f / math.sqrt(max(1e-12, 1 - zeta * zeta))),
                     damping_ratio=zeta, amplitude=float(math.exp(icept)), crossings=crossings,
                     early=early, half_cycles=len(tp), t0=float(t0), t1=float(t1), cycles=float(tw[-1] * f))
