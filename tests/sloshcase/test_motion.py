"""The motion formulas moved to sloshcase (plain math): the MPS name is the same function, and
mps.physics.motion.compiled() gives numba.njit versions with bit-identical results."""
import math

import numpy as np
import pytest

import mps.physics.motion as mpm
from sloshcase import motion as sm

NAMES = ("sway_displacement", "sway_velocity", "sway_acceleration")


def test_mps_motion_is_the_shared_one():
    for name in (*NAMES, "ramp", "stop_instant"):
        assert getattr(mpm, name) is getattr(sm, name)


@pytest.mark.parametrize("name", NAMES)
def test_njit_compiles_to_bit_identical_results(name):
    f = getattr(sm, name)
    jf = getattr(mpm.compiled(), name)
    ts = np.concatenate([np.linspace(-0.1, 4.0, 397), [0.0, 0.5, 2.25, 2.2500000001]])
    for A, fr, ramp, stop in ((0.015, 1.2, 0.0, 0.0), (0.015, 1.0, 0.5, 2.0), (0.01, 0.7, 1.3, 0.0)):
        got = np.array([jf(t, A, fr, ramp, stop) for t in ts])
        ref = np.array([f(t, A, fr, ramp, stop) for t in ts])
        assert np.array_equal(got, ref), name  # bit for bit, not approximately


def test_velocity_is_the_derivative_of_the_displacement():
    # an independent check of the formulas: central differences of x(t) and v(t)
    A, fr, ramp, stop, h = 0.015, 1.0, 0.5, 2.0, 1e-6
    for t in np.linspace(0.01, 3.0, 41):
        if abs(t - ramp) < 1e-3 or abs(t - sm.stop_instant(stop, fr, ramp)) < 1e-3:
            continue  # the kinks: the ramp end (d2r jumps) and the stop (a jumps)
        v_fd = (sm.sway_displacement(t + h, A, fr, ramp, stop) - sm.sway_displacement(t - h, A, fr, ramp, stop)) / (2 * h)
        a_fd = (sm.sway_velocity(t + h, A, fr, ramp, stop) - sm.sway_velocity(t - h, A, fr, ramp, stop)) / (2 * h)
        # central differences, h = 1e-6 s: measured max error 1.4e-11 m/s (v) and 8.9e-11 m/s^2 (a)
        # over these 41 instants (rounding ~ 1e-17 / h dominates); tolerances 3.5x and 3.4x that
        assert sm.sway_velocity(t, A, fr, ramp, stop) == pytest.approx(v_fd, abs=5e-11)
        assert sm.sway_acceleration(t, A, fr, ramp, stop) == pytest.approx(a_fd, abs=3e-10)
    assert sm.stop_instant(stop, fr, ramp) == pytest.approx(2.25)  # first crest after 2 s at 1 Hz
    assert math.cos(2 * math.pi * fr * 2.25) == pytest.approx(0.0, abs=1e-12)
