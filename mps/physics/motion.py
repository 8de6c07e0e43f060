"""Prescribed tank motion: the formulas live in :mod:`sloshcase.motion` (shared with OpenFOAM and
the judge); this module keeps the name the MPS layers use.

The MPS step evaluates the motion on the host (``mps.step.tank_motion``), where the plain functions
serve as they are: bit-identical to the former copy here.  Compiled code that needs them (a kernel
moving the walls itself, say) takes :func:`compiled`: the same functions under ``numba.njit``, each
recompiled with the helpers it calls bound to their compiled versions (tests/sloshcase/test_motion.py
checks them bit for bit against the plain ones)."""
from __future__ import annotations

import types
from functools import lru_cache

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


__all__ = ["ramp", "stop_instant", "sway_acceleration", "sway_displacement", "sway_velocity", "compiled"]
