"""Prescribed tank motion: the formulas live in :mod:`sloshcase.motion` (shared with OpenFOAM and
the judge); this module keeps the name the MPS layers use.  They are plain ``math`` functions, so
``numba.njit`` compiles them unchanged (tests/sloshcase/test_motion.py) and the host-side step
calls them as they are: results bit-identical to the former copy here."""
from sloshcase.motion import _hold, ramp, stop_instant, sway_acceleration, sway_displacement, sway_velocity

__all__ = ["ramp", "stop_instant", "sway_acceleration", "sway_displacement", "sway_velocity", "_hold"]
