"""Prescribed tank motion (SPEC section 2): sway x(t) = A r(t) sin(2 pi f t).

r(t) is the optional start-up ramp.  With ``ramp_time = 0`` the start is impulsive, like the
paper's eq. (9): the tank jumps to velocity A*2*pi*f at t = 0.  With ``ramp_time = T_r > 0``

    r(t) = (1 - cos(pi t / T_r)) / 2   for t < T_r,   r(t) = 1 afterwards,

so displacement, velocity and acceleration all start from zero.  Both solvers use these two
functions (the OpenFOAM side tabulates them for ``tabulated6DoFMotion``), so the two start the
same way.  Plain scalar functions: they compile with ``numba.njit`` and as CUDA device functions.

With ``stop_time = T_s > 0`` (free-decay runs: excite, then let the liquid slosh freely) the tank
stops at the first crest or trough at or after T_s (where its velocity is zero, see
:func:`stop_instant`) and stays at that displacement: x, v and a are continuous except for a jump
of a from -x omega^2 to 0.

With ``phase = phi`` the sine is x(t) = A r(t) sin(2 pi f t + phi): phi = pi/2 starts the tank at
rest at a crest (x(0) = A, v(0) = 0), a smooth start without a ramp.  phi = 0 gives exactly the
former expressions (adding 0.0 is exact), so existing configurations give bit-identical motions.

Any other prescribed motion is a table (``[motion] kind = "table"``, :class:`TableMotion`): a CSV
of t, x (and optionally z and pitch) interpolated by a not-a-knot cubic spline; velocity and
acceleration are its first and second derivatives (C2 inside the table).  :func:`from_config` gives
the one motion object both solvers, the judge and the OpenFOAM table writer evaluate: ``state(t)``
-> (x, v, a) along the sway axis, ``heave(t)`` -> (z, w, a_z), ``pitch(t)`` -> (theta, theta',
theta'') [rad, rad/s, rad/s^2].

Pitch.  The table's ``pitch`` column is an angle in degrees (as OpenFOAM's tabulated6DoFMotion
writes it), a right-handed rotation about the +y axis (the tank axis of the cylinder) through the
point ``motion.pivot`` = (x_p, z_p) of the tank at t = 0: a tank point at r (tank coordinates)
is at  p + d(t) + R(theta) (r - p)  with d = (x - x(0), z - z(0)) and
R(theta) = [[cos, sin], [-sin, cos]] in (x, z), so a positive pitch lowers the +x end.

The tank's reference position is x(0): a solver places the tank there at t = 0 and moves it by
x(t) - x(0) (``offset(t)``); since a constant translation changes nothing physical, a table or a
phase that starts away from 0 does not make the tank jump in its first step.  ``forces.csv``
reports x(t) itself.
"""
import bisect
import csv
import math


def stop_instant(stop_time, frequency, ramp_time, phase=0.0):
    """The instant t_s >= max(stop_time, ramp_time) where the sway stops: the first zero of
    cos(2 pi f t + phase), i.e. t_s = (1/4 + k/2 - phase/(2 pi)) / f with t_s >= 0.  0 when
    stop_time <= 0 (the tank never stops)."""
    if stop_time <= 0.0:
        return 0.0
    t0 = max(stop_time, ramp_time)
    ph = phase / (2.0 * math.pi)
    k = math.ceil(2.0 * (t0 * frequency + ph - 0.25) - 1e-9)
    kmin = math.ceil(2.0 * (ph - 0.25) - 1e-9)  # 0 for phase = 0: t_s >= 0
    return (0.25 + 0.5 * max(k, kmin) - ph) / frequency


def _hold(t, frequency, ramp_time, stop_time, phase=0.0):
    """t itself while the tank moves, t_s once it has stopped (and whether it has)."""
    if stop_time > 0.0:
        ts = stop_instant(stop_time, frequency, ramp_time, phase)
        if t >= ts:
            return ts, True
    return t, False


def ramp(t, ramp_time):
    """Ramp factor r(t) in [0, 1] and its time derivative dr/dt [1/s]."""
    if ramp_time <= 0.0 or t >= ramp_time:
        return 1.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0
    a = math.pi / ramp_time
    return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t)


def sway_displacement(t, amplitude, frequency, ramp_time, stop_time=0.0, phase=0.0):
    """Tank displacement x(t) [m] along the sway axis."""
    t, _ = _hold(t, frequency, ramp_time, stop_time, phase)
    r, _ = ramp(t, ramp_time)
    return amplitude * r * math.sin(2.0 * math.pi * frequency * t + phase)


def sway_velocity(t, amplitude, frequency, ramp_time, stop_time=0.0, phase=0.0):
    """Tank velocity dx/dt [m/s]."""
    t, stopped = _hold(t, frequency, ramp_time, stop_time, phase)
    if stopped:
        return 0.0
    w = 2.0 * math.pi * frequency
    r, dr = ramp(t, ramp_time)
    return amplitude * (dr * math.sin(w * t + phase) + r * w * math.cos(w * t + phase))


def sway_acceleration(t, amplitude, frequency, ramp_time, stop_time=0.0, phase=0.0):
    """Tank acceleration d2x/dt2 [m/s^2] (used to extrapolate wall pressure into dummies)."""
    t, stopped = _hold(t, frequency, ramp_time, stop_time, phase)
    if stopped:
        return 0.0
    w = 2.0 * math.pi * frequency
    r, dr = ramp(t, ramp_time)
    if ramp_time > 0.0 and 0.0 < t < ramp_time:
        a = math.pi / ramp_time
        ddr = 0.5 * a * a * math.cos(a * t)
    else:
        ddr = 0.0
    s, c = math.sin(w * t + phase), math.cos(w * t + phase)
    return amplitude * (ddr * s + 2.0 * dr * w * c - r * w * w * s)


# --------------------------------------------------------------------------- motion objects
class MotionError(ValueError):
    """A motion that cannot be used: the message (one line) names the key and the problem."""


class SineMotion:
    """x(t) = A r(t) sin(2 pi f t + phase) with its ramp and stop (the scalar functions above)."""

    kind = "sine"

    def __init__(self, amplitude, frequency, ramp_time=0.0, stop_time=0.0, phase=0.0):
        self.amplitude, self.frequency = float(amplitude), float(frequency)
        self.ramp_time, self.stop_time, self.phase = float(ramp_time), float(stop_time), float(phase)
        self.x0 = self.position(0.0)

    def _args(self):
        return self.amplitude, self.frequency, self.ramp_time, self.stop_time, self.phase

    def position(self, t):
        """x(t) [m]."""
        return sway_displacement(t, *self._args())

    def state(self, t):
        """(x, v, a) [m, m/s, m/s^2] along the sway axis at time t [s]."""
        a = self._args()
        return sway_displacement(t, *a), sway_velocity(t, *a), sway_acceleration(t, *a)

    def offset(self, t):
        """x(t) - x(0) [m]: how far the tank has moved from where it stood at t = 0."""
        return self.position(t) - self.x0

    def heave(self, t):
        """(z, w, a_z): a sine is a sway only."""
        return 0.0, 0.0, 0.0

    @property
    def has_heave(self):
        return False

    def pitch(self, t):
        """(theta, theta', theta''): a sine is a sway only."""
        return 0.0, 0.0, 0.0

    @property
    def has_pitch(self):
        return False

    def rotation_bounds(self):
        return 0.0, 0.0, 0.0

    def speed_bound(self):
        """A bound of |v| [m/s] (A omega, the former velocity scale)."""
        return self.amplitude * 2 * math.pi * self.frequency

    def accel_bound(self):
        """A bound of |a| [m/s^2] (A omega^2)."""
        w = 2 * math.pi * self.frequency
        return self.amplitude * w * w

    def excursion(self, t_end):
        """Largest |x(t) - x(0)| [m] over [0, t_end] (A + |x(0)| bounds it)."""
        return self.amplitude + abs(self.x0) if self.x0 else self.amplitude

    def describe(self):
        return (f"sine A = {self.amplitude:g} m, f = {self.frequency:g} Hz, phase = {self.phase:g} rad, "
                f"ramp = {self.ramp_time:g} s, stop = {self.stop_time:g} s")


def _not_a_knot(t, y):
    """Second derivatives M_i of the not-a-knot cubic spline through (t_i, y_i), n >= 4.

    Interior rows: h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (s_i - s_{i-1}), with
    s_i = (y_{i+1} - y_i) / h_i.  Not-a-knot (the third derivative is continuous at t_1 and t_{n-2}):
    M_0 = (1 + r0) M_1 - r0 M_2 with r0 = h_0 / h_1, and the mirror image at the end; substituted,
    the system is tridiagonal in M_1 .. M_{n-2} (Thomas algorithm)."""
    n = len(t)
    h = [t[i + 1] - t[i] for i in range(n - 1)]
    s = [(y[i + 1] - y[i]) / h[i] for i in range(n - 1)]
    m = n - 2  # unknowns M_1 .. M_{n-2}
    lo, di, up, rhs = [0.0] * m, [0.0] * m, [0.0] * m, [0.0] * m
    for k in range(m):
        i = k + 1
        lo[k], di[k], up[k] = h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]
        rhs[k] = 6.0 * (s[i] - s[i - 1])
    r0, r1 = h[0] / h[1], h[n - 2] / h[n - 3]
    # row of M_1: h0 M_0 = h0 (1 + r0) M_1 - h0 r0 M_2
    di[0] += h[0] * (1.0 + r0)
    up[0] -= h[0] * r0
    # row of M_{n-2}: h_{n-2} M_{n-1} = h_{n-2} (1 + r1) M_{n-2} - h_{n-2} r1 M_{n-3}
    di[m - 1] += h[n - 2] * (1.0 + r1)
    lo[m - 1] -= h[n - 2] * r1
    for k in range(1, m):  # forward sweep
        w = lo[k] / di[k - 1]
        di[k] -= w * up[k - 1]
        rhs[k] -= w * rhs[k - 1]
    M = [0.0] * n
    M[m] = rhs[m - 1] / di[m - 1]
    for k in range(m - 2, -1, -1):
        M[k + 1] = (rhs[k] - up[k] * M[k + 2]) / di[k]
    M[0] = (1.0 + r0) * M[1] - r0 * M[2]
    M[n - 1] = (1.0 + r1) * M[n - 2] - r1 * M[n - 3]
    return M


class _Spline:
    """A cubic spline y(t) with derivatives, evaluated with the knot interval found by bisection."""

    def __init__(self, t, y):
        self.t, self.y, self.M = list(t), list(y), _not_a_knot(t, y)

    def __call__(self, t):
        """(y, y', y'') at t; the end polynomials extend it outside [t_0, t_n-1]."""
        ts, ys, M = self.t, self.y, self.M
        i = min(max(bisect.bisect_right(ts, t) - 1, 0), len(ts) - 2)
        h = ts[i + 1] - ts[i]
        a, b = (ts[i + 1] - t) / h, (t - ts[i]) / h
        y = a * ys[i] + b * ys[i + 1] + ((a ** 3 - a) * M[i] + (b ** 3 - b) * M[i + 1]) * h * h / 6.0
        dy = (ys[i + 1] - ys[i]) / h + ((1.0 - 3.0 * a * a) * M[i] + (3.0 * b * b - 1.0) * M[i + 1]) * h / 6.0
        ddy = a * M[i] + b * M[i + 1]
        return y, dy, ddy


TABLE_COLUMNS = ("t", "x", "z", "pitch")  # s, m, m, degrees
ROTATION_COLUMNS = ("roll", "yaw")  # not supported (a 2D section and the cylinder's sway plane have pitch only)


def read_table(path, key="motion.table"):
    """Columns of a motion table CSV: a header row naming the columns (``t``, ``x``, optionally
    ``z``; any order), then one row per instant; lines starting with ``#`` are comments.
    Returns {name: [floats]}.  MotionError (one line, naming ``key``) for every defect."""
    where = f"{key} = {str(path)!r}"
    try:
        with open(path, newline="") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as e:
        raise MotionError(f"{where}: cannot read the file ({e.strerror})") from None
    if not lines:
        raise MotionError(f"{where}: empty table (expected a header t,x[,z][,pitch] and at least 4 rows)")
    rows = list(csv.reader(lines))
    header = [c.strip().lower() for c in rows[0]]
    for c in header:
        if c in ROTATION_COLUMNS:
            raise MotionError(f"{where}: column '{c}': only pitch (about the y axis) is supported (columns allowed: "
                              f"{', '.join(TABLE_COLUMNS)})")
        if c not in TABLE_COLUMNS:
            raise MotionError(f"{where}: unknown column {c!r} in the header; allowed: {', '.join(TABLE_COLUMNS)}")
    if len(set(header)) != len(header):
        raise MotionError(f"{where}: a column appears twice in the header {','.join(header)}")
    for need in ("t", "x"):
        if need not in header:
            raise MotionError(f"{where}: missing column '{need}' (header: {','.join(header)}; needed: t, x; optional: z, pitch)")
    cols = {c: [] for c in header}
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise MotionError(f"{where}: data row {n - 1} has {len(row)} values, the header {len(header)}")
        for c, v in zip(header, row):
            try:
                f = float(v)
            except ValueError:
                raise MotionError(f"{where}: data row {n - 1}, column {c}: {v.strip()!r} is not a number") from None
            if not math.isfinite(f):
                raise MotionError(f"{where}: data row {n - 1}, column {c}: {v.strip()} (NaN or infinite values are not allowed)")
            cols[c].append(f)
    if len(cols["t"]) < 4:
        raise MotionError(f"{where}: {len(cols['t'])} rows; at least 4 are needed (cubic spline)")
    t = cols["t"]
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise MotionError(f"{where}: t is not strictly increasing at data row {i + 1} "
                              f"(t = {t[i - 1]:g} s then {t[i]:g} s)")
    return cols


class TableMotion:
    """A tabulated motion: x(t) (and z(t), pitch(t)) through a not-a-knot cubic spline of the table's rows;
    v and a are the spline's derivatives.  Interpolation error of a smooth motion with row spacing
    h: O(h^4) in x, O(h^3) in v, O(h^2) in a (a table of A sin(omega t) at h = 5 ms, omega = 7.5
    rad/s: about 1e-10 m, 1e-7 m/s, 1e-4 m/s^2; tests/sloshcase/test_motion_table.py)."""

    kind = "table"

    def __init__(self, t, x, z=None, source="", pitch=None):
        self.source = source
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self._x = _Spline(t, x)
        self._z = _Spline(t, z) if z is not None and any(v != 0.0 for v in z) else None
        # pitch: degrees in the file, radians here
        self._p = (_Spline(t, [math.radians(v) for v in pitch]) if pitch is not None and any(v != 0.0 for v in pitch)
                   else None)
        self.x0 = self.position(0.0)
        self._t = list(t)
        self._vmax = self._amax = None

    @classmethod
    def from_csv(cls, path, key="motion.table"):
        cols = read_table(path, key)
        return cls(cols["t"], cols["x"], cols.get("z"), source=str(path), pitch=cols.get("pitch"))

    def position(self, t):
        return self._x(t)[0]

    def state(self, t):
        return self._x(t)

    def offset(self, t):
        return self.position(t) - self.x0

    def heave(self, t):
        """(z, w, a_z) [m, m/s, m/s^2] of the table's z column (zeros without one)."""
        if self._z is None:
            return 0.0, 0.0, 0.0
        return self._z(t)

    @property
    def has_heave(self):
        return self._z is not None

    def pitch(self, t):
        """(theta, dtheta/dt, d2theta/dt2) [rad, rad/s, rad/s^2] of the table's pitch column (zeros without one)."""
        if self._p is None:
            return 0.0, 0.0, 0.0
        return self._p(t)

    @property
    def has_pitch(self):
        return self._p is not None

    def rotation_bounds(self):
        """(max |theta|, max |theta'|, max |theta''|) over the table [rad, rad/s, rad/s^2] (8 samples per
        row interval; zeros without a pitch column)."""
        if self._p is None:
            return 0.0, 0.0, 0.0
        if getattr(self, "_rot", None) is None:
            vals = [self._p(t) for t in self._samples()]
            self._rot = tuple(max(abs(v[k]) for v in vals) for k in range(3))
        return self._rot

    def _samples(self, t_end=None, per_interval=8):
        t1 = self.t1 if t_end is None else min(self.t1, t_end)
        ts = [ti for ti in self._t if ti <= t1]
        out = []
        for i in range(len(ts) - 1):
            for k in range(per_interval):
                out.append(ts[i] + (ts[i + 1] - ts[i]) * k / per_interval)
        out.append(t1)
        return out

    def speed_bound(self):
        """max |v| [m/s] of the translation (x, and z with a z column) over the table (8 samples per row
        interval; computed once)."""
        if self._vmax is None:
            self._vmax = max(math.hypot(self._x(t)[1], self.heave(t)[1]) for t in self._samples())
        return self._vmax

    def accel_bound(self):
        """max |a| [m/s^2] of the translation over the table (a is piecewise linear: its row values bound it)."""
        if self._amax is None:
            self._amax = max(math.hypot(self._x(t)[2], self.heave(t)[2]) for t in self._samples())
        return self._amax

    def excursion(self, t_end):
        return max(abs(self.offset(t)) for t in self._samples(t_end))

    def describe(self):
        extra = (", with z" if self.has_heave else "") + (", with pitch" if self.has_pitch else "")
        return f"table {self.source} ({len(self._t)} rows, t = {self.t0:g} .. {self.t1:g} s{extra})"


_TABLES = {}


def load_table(path, key="motion.table"):
    """TableMotion of ``path``, cached by (path, modification time, size)."""
    import os

    try:
        st = os.stat(path)
    except OSError as e:
        raise MotionError(f"{key} = {str(path)!r}: cannot read the file ({e.strerror})") from None
    k = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    if k not in _TABLES:
        _TABLES[k] = TableMotion.from_csv(path, key)
    return _TABLES[k]


def from_config(m):
    """The motion object of a ``[motion]`` section (``sloshcase.config.Motion``)."""
    if getattr(m, "kind", "sine") == "table":
        return load_table(m.table)
    return SineMotion(m.amplitude, m.frequency, m.ramp_time, m.stop_time, getattr(m, "phase", 0.0))
