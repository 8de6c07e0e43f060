"""Prescribed tank motion: the formulas live in :mod:`sloshcase.motion` (shared with OpenFOAM and
the judge); this module keeps the name the MPS layers use.

The MPS step evaluates the motion on the host (``mps.step.tank_motion``), where the plain functions
serve as they are: bit-identical to the former copy here.  Compiled code that needs them (a kernel
moving the walls itself, say) takes :func:`compiled`: the same functions under ``numba.njit``, each
recompiled with the helpers it calls bound to their compiled versions (tests/sloshcase/test_motion.py
checks them bit for bit against the plain ones)."""
from __future__ import annotations

import math
import types
from functools import lru_cache

import numpy as np

from sloshcase import motion as _shared
from sloshcase.motion import _hold, ramp, stop_instant, sway_acceleration, sway_displacement, sway_velocity

_ORDER = ("stop_instant", "ramp", "_hold", "sway_displacement", "sway_velocity", "sway_acceleration")


@lru_cache(maxsize=None)
def compiled() -> types.SimpleNamespace:
    """``numba.njit`` versions of the shared motion functions (compiled lazily, on first call)."""
    import numba

    env = dict(vars(_shared))
    out = {}
    for name in _ORDER:  # helpers first: each later function sees the compiled ones in its globals
        f = getattr(_shared, name)
        g = types.FunctionType(f.__code__, env, name, f.__defaults__, f.__closure__)
        out[name] = env[name] = numba.njit(g)
    return types.SimpleNamespace(**out)


__all__ = ["ramp", "stop_instant", "sway_acceleration", "sway_displacement", "sway_velocity", "compiled", "RigidState"]


# ----------------------------------------------------------------------------- rigid tank motion
class RigidState:
    """The tank's rigid motion at one instant, as the step's stages take it (sloshcase.motion, "Pitch"):
    a tank point at r (tank coordinates, where it stood at t = 0) is at c + R(theta) (r - p), with p the
    pivot, c = p + d the pivot's position now and d = (x - x(0), z - z(0)) the translation;
    R(theta) = [[cos, sin], [-sin, cos]] in (x, z) (right-handed about +y).  Its velocity is
    (v_x + omega z', v_z - omega x') and its acceleration (a_x + alpha z' - omega^2 x',
    a_z - alpha x' - omega^2 z'), with (x', z') = R (r - p).

    ``walls``: (d_x, d_z, v_x, v_z, cos, sin, omega, p_x, p_z), what bodies.move_walls reads;
    ``accel``: (a_x, a_z, alpha, omega, c_x, c_z), what the stages that need a wall point's
    acceleration read (dummy extrapolation, fluid-side wall pressure).  A pure sway is
    (x - x0, 0, v, 0, 1, 0, 0, 0, 0) and (a, 0, 0, 0, x - x0, 0): the former arguments, bit for bit."""

    __slots__ = ("x", "v", "a", "theta", "walls", "accel")

    def __init__(self, motion, pivot, t):
        x, v, a = motion.state(t)
        z, w, az = motion.heave(t)
        th, om, al = motion.pitch(t)
        z0 = motion.heave(0.0)[0] if motion.has_heave else 0.0
        dx, dz = x - motion.x0, (z - z0) if motion.has_heave else 0.0
        px, pz = (float(pivot[0]), float(pivot[1])) if motion.has_pitch else (0.0, 0.0)
        c, s = (math.cos(th), math.sin(th)) if motion.has_pitch else (1.0, 0.0)
        self.x, self.v, self.a, self.theta = x, v, a, th
        self.walls = (float(dx), float(dz), float(v), float(w), c, s, float(om), px, pz)
        self.accel = (float(a), float(az), float(al), float(om), px + dx, pz + dz)

    def rotate(self, f):
        """A vector of the tank frame (3,) in the inertial frame: R(theta) applied to its x-z part."""
        c, s = self.walls[4], self.walls[5]
        if s == 0.0 and c == 1.0:
            return f
        out = np.array(f, dtype=np.float64, copy=True)
        out[0] = c * f[0] + s * f[2]
        out[2] = -s * f[0] + c * f[2]
        return out

    def to_tank(self, pos):
        """Inertial positions (N, 3) -> tank coordinates: p + R^T (r - c)."""
        dx, dz, _, _, c, s, _, px, pz = self.walls
        if s == 0.0 and c == 1.0 and dz == 0.0:
            out = np.array(pos, dtype=np.float64, copy=True)
            out[:, 0] -= dx
            return out
        rx = pos[:, 0] - (px + dx)
        rz = pos[:, 2] - (pz + dz)
        out = np.array(pos, dtype=np.float64, copy=True)
        out[:, 0] = px + c * rx - s * rz
        out[:, 2] = pz + s * rx + c * rz
        return out
