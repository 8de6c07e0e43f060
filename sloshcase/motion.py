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
"""
import math


def stop_instant(stop_time, frequency, ramp_time):
    """The instant t_s >= max(stop_time, ramp_time) where the sway stops: the first zero of
    cos(2 pi f t), i.e. t_s = (1/4 + k/2) / f.  0 when stop_time <= 0 (the tank never stops)."""
    if stop_time <= 0.0:
        return 0.0
    t0 = max(stop_time, ramp_time)
    k = math.ceil(2.0 * (t0 * frequency - 0.25) - 1e-9)
    return (0.25 + 0.5 * max(k, 0)) / frequency


def _hold(t, frequency, ramp_time, stop_time):
    """t itself while the tank moves, t_s once it has stopped (and whether it has)."""
    if stop_time > 0.0:
        ts = stop_instant(stop_time, frequency, ramp_time)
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


def sway_displacement(t, amplitude, frequency, ramp_time, stop_time=0.0):
    """Tank displacement x(t) [m] along the sway axis."""
    t, _ = _hold(t, frequency, ramp_time, stop_time)
    r, _ = ramp(t, ramp_time)
    return amplitude * r * math.sin(2.0 * math.pi * frequency * t)


def sway_velocity(t, amplitude, frequency, ramp_time, stop_time=0.0):
    """Tank velocity dx/dt [m/s]."""
    t, stopped = _hold(t, frequency, ramp_time, stop_time)
    if stopped:
        return 0.0
    w = 2.0 * math.pi * frequency
    r, dr = ramp(t, ramp_time)
    return amplitude * (dr * math.sin(w * t) + r * w * math.cos(w * t))


def sway_acceleration(t, amplitude, frequency, ramp_time, stop_time=0.0):
    """Tank acceleration d2x/dt2 [m/s^2] (used to extrapolate wall pressure into dummies)."""
    t, stopped = _hold(t, frequency, ramp_time, stop_time)
    if stopped:
        return 0.0
    w = 2.0 * math.pi * frequency
    r, dr = ramp(t, ramp_time)
    if ramp_time > 0.0 and 0.0 < t < ramp_time:
        a = math.pi / ramp_time
        ddr = 0.5 * a * a * math.cos(a * t)
    else:
        ddr = 0.0
    s, c = math.sin(w * t), math.cos(w * t)
    return amplitude * (ddr * s + 2.0 * dr * w * c - r * w * w * s)
