"""mps.wall_pressure = "fluid": the wall pressure of the force integral and the probes taken from the
fluid side (bodies.wall_pressure_fluid).  Checks: exact for a pressure field in balance with
gravity and the tank acceleration (the extrapolation's analytic value), dry walls and clamping, the
config key, and the tank at rest (Fz against the weight, as tests/mps/test_hydrostatic.py)."""
import math

import numpy as np
import pytest

from mps import config as C
from mps.backends import bodies as B
from mps.backends import cpu_kernels as K
from mps.physics.kernels import DUMMY, FLUID, WALL
from mps.physics.lattice import LatticeConstants
from mps.run import Simulation, resolve_config
from mps.step import advance

L0 = 0.01
RHO, G = 1000.0, 9.81


def _consts(lc):
    z = {k: 0.0 for k in B.Consts._fields}
    z.update(rho=RHO, g=G, re_n=lc.re_n, re_lap=lc.re_lap, n0=lc.n0, dim=2.0, l0=L0,
             fallback_det=B.CORRECTION_FALLBACK_DET, dummy_mode=0, gradient=0, shift=0)
    return B.Consts(**z)


def _block(seed=3):
    """A disordered 2D block of fluid (z > 0) over one row of wall particles at z = -l0/2, a dummy row
    below, and one wall particle far away (dry)."""
    rng = np.random.default_rng(seed)
    xs = np.arange(-10, 11) * L0
    fluid = np.array([(x, 0.0, (k + 0.5) * L0) for x in xs for k in range(8)])
    fluid[:, [0, 2]] += 0.15 * L0 * rng.uniform(-1, 1, (len(fluid), 2))
    wall = np.array([(x, 0.0, -0.5 * L0) for x in xs] + [(1.0, 0.0, -0.5 * L0)])
    dummy = np.array([(x, 0.0, -1.5 * L0) for x in xs])
    pos = np.vstack([fluid, wall, dummy])
    ptype = np.array([FLUID] * len(fluid) + [WALL] * len(wall) + [DUMMY] * len(dummy), np.int8)
    return pos, ptype


def test_fluid_side_pressure_is_exact_for_a_field_in_balance_with_gravity_and_the_tank_acceleration():
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    pos, ptype = _block()
    ax, az = 2.5, -1.5  # m/s^2, the tank's (translation): dP/dx = -rho ax, dP/dz = -rho (g + az)
    mo = (ax, az, 0.0, 0.0, 0.0, 0.0)  # mps.physics.motion.RigidState.accel
    p_exact = 2000.0 - RHO * ax * pos[:, 0] - RHO * (G + az) * pos[:, 2]
    p = np.where(ptype == FLUID, p_exact, -123.0)  # wall/dummy values must not enter
    ptr, idx = K.neighbour_list(pos, 1.3 * lc.re_n)
    pw = np.zeros(len(pos))
    K.wall_pressure_fluid(pos, p, ptype, ptr, idx, _consts(lc), mo, pw)
    walls = np.flatnonzero(ptype == WALL)
    wet, dry = walls[:-1], walls[-1]
    assert np.max(np.abs(pw[wet] - p_exact[wet])) < 1e-9 * np.max(np.abs(p_exact)), pw[wet] - p_exact[wet]
    assert pw[dry] == 0.0  # no fluid neighbour
    others = ptype != WALL
    assert np.array_equal(pw[others], p[others])  # fluid and dummies keep their own value
    # a field that extrapolates below zero is clamped at 0, like the solved pressures
    K.wall_pressure_fluid(pos, p - 5000.0, ptype, ptr, idx, _consts(lc), mo, pw)
    assert np.all(pw[walls] == 0.0)


def test_wall_pressure_key_is_checked():
    with pytest.raises(C.ConfigError, match="mps.wall_pressure"):
        resolve_config("hydrostatic_cylinder", [{"mps": {"wall_pressure": "extrapolated"}}])


def test_tank_at_rest_the_fluid_side_force_carries_the_weight():
    """20 mm, corrected_ops (whose force is the wall integral), 1.5 s: both wall pressures give Fz
    within 3 % of the exact weight and within 1.5 % of each other (measured: 0.987 / 0.993 of the
    lattice's weight over 1.5-2 s, BENCHMARKS.md, "Wall pressure from the fluid side")."""
    out = {}
    for mode in ("solved", "fluid"):
        cfg = resolve_config("hydrostatic_cylinder", [{"mps": {"dx": 0.02, "scheme": "corrected_ops",
                                                                "wall_pressure": mode}}])
        sim = Simulation(cfg)
        fz, fx = [], []
        while sim.t < 1.5 - 1e-9:
            info = advance(sim.backend, sim.state, cfg, sim.t)
            sim.t = info.t
            if sim.t > 1.0:
                fz.append(info.force[2] * cfg.tank.length)
                fx.append(info.force[0] * cfg.tank.length)
        out[mode] = (np.mean(fz), np.mean(fx))
        R = cfg.tank.radius
        weight = RHO * G * math.pi * R * R / 2 * cfg.tank.length
    for mode, (fz, fx) in out.items():
        assert abs(-fz / weight - 1) < 0.03, (mode, fz, weight)
        assert abs(fx) < 0.01 * weight, (mode, fx)
    assert abs(out["fluid"][0] / out["solved"][0] - 1) < 0.015, out
