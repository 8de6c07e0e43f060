"""Slow sway, 2D: f = 0.3 Hz, A = 0.05 m, ramped start (one period), l0 = 0.02 m, 10 s.

The amplitude of Fx at the forcing frequency (least-squares fit of sin, cos and a constant over
t >= 3.33 s, two periods after the ramp; free sloshing near 1.2 Hz excited by the start averages
out of the fit) must be within 1 % of undamped linear theory for the same tank:
|F| = m_L w^2 A |1 + sum_n (m_n/m_L) w^2 / (w_n^2 - w^2)| = 15.04 N (compare.theory, P2 finite
elements, six modes: rigid-body part 14.49 N plus the sloshing correction).  The phase must be
that of the rigid-body load, F in phase with x (within 0.5 degrees).  Measured (this test;
BENCHMARKS.md "Slow sway against linear theory"): 14.995 N (-0.3 %; the particle lattice holds 0.4 %
less water than the tank at l0 = 0.02 m), phase -0.15 deg.  The tolerances are ~3x those errors: the
lattice water deficit of 2bb0ca1's parent (-4.2 %, 14.41 N) fails them.
"""
import math

import numpy as np

from compare.theory import sway_force_amplitude
from mps.run import Simulation, resolve_config


def test_slow_sway_matches_linear_theory():
    f, A, ramp = 0.3, 0.05, 1 / 0.3
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.02}, "motion": {"frequency": f, "amplitude": A, "ramp_time": ramp},
                                               "time": {"t_end": 10.0, "output_interval": 0.0}}])
    res = Simulation(cfg).run(None, progress=False)
    t, fx = res.times, res.forces[:, 0]
    w = 2 * math.pi * f
    m = t >= ramp
    M = np.column_stack([np.sin(w * t[m]), np.cos(w * t[m]), np.ones(m.sum())])
    c, *_ = np.linalg.lstsq(M, fx[m], rcond=None)
    amp = math.hypot(c[0], c[1])
    phase = math.degrees(math.atan2(c[1], c[0]))
    theory = float(sway_force_amplitude(cfg.tank.radius, cfg.tank.fill, cfg.tank.length, A, [f])[0])
    assert abs(theory - 15.04) < 0.05  # the value the docstring quotes
    assert abs(amp / theory - 1) < 0.01, (amp, theory, phase)
    assert abs(phase) < 0.5, (amp, theory, phase)
