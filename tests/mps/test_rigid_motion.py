"""The MPS tank's rigid motion from a motion table: sway x, heave z and pitch about motion.pivot
(mps.physics.motion.RigidState, bodies.move_walls; sloshcase.motion "Pitch").

* kinematics: the walls' positions are c + R (r - p); their velocities and the accelerations the
  dummy extrapolation uses are the time derivatives of those positions (finite differences);
  a sway is the former (x - x0, v) exactly;
* physics at rest: a tank tilted slowly to 4 degrees and held carries the liquid's weight straight
  down (Fx = 0 in the inertial frame, both force columns: the wall integral turns with the tank),
  with a level free surface, and its tank-fixed gauges read the tilt;
* heave: a liquid heaved with its tank feels Fz = -W (1 + z''/g) (as the OpenFOAM test of
  tests/foam/test_openfoam_runs.py).
"""
import math

import numpy as np
import pytest

from mps.backends import cpu_kernels as K
from mps.physics.kernels import DUMMY, FLUID, WALL, rigid_acceleration
from mps.physics.motion import RigidState
from mps.run import Simulation, resolve_config
from mps.step import advance
from sloshcase.motion import SineMotion, TableMotion


def _table(fn, t_end, dt=0.005, cols=("x", "z", "pitch")):
    t = [i * dt for i in range(int(round(t_end / dt)) + 1)]
    vals = [fn(ti) for ti in t]
    return TableMotion(t, [v[0] for v in vals], [v[1] for v in vals], pitch=[v[2] for v in vals])


def _motion(t):  # x [m], z [m], pitch [deg]: all three at once, smooth
    return 0.01 * math.sin(3.0 * t), 0.004 * (1 - math.cos(2.0 * t)), 5.0 * math.sin(2.5 * t)


def _walls(rig, ref):
    pos = np.zeros_like(ref)
    vel = np.zeros_like(ref)
    K.move_walls(pos, vel, np.full(len(ref), WALL, np.int8), ref, rig.walls)
    return pos, vel


def test_walls_follow_the_rigid_motion_and_their_derivatives():
    mo = _table(_motion, 3.0)
    pivot = [0.1, -0.2]
    rng = np.random.default_rng(0)
    ref = np.zeros((50, 3))
    ref[:, [0, 2]] = rng.uniform(-0.3, 0.3, (50, 2))
    ref[:, 1] = rng.uniform(-0.1, 0.1, 50)
    t, h = 1.3, 1e-4
    rig = RigidState(mo, pivot, t)
    pos, vel = _walls(rig, ref)
    # position: c + R(theta) (r - p) with R = [[cos, sin], [-sin, cos]] in (x, z)
    th = math.radians(_motion(t)[2])
    x, z = _motion(t)[0] - _motion(0.0)[0], _motion(t)[1] - _motion(0.0)[1]
    rx, rz = ref[:, 0] - pivot[0], ref[:, 2] - pivot[1]
    assert np.allclose(pos[:, 0], pivot[0] + x + math.cos(th) * rx + math.sin(th) * rz, atol=1e-9)
    assert np.allclose(pos[:, 2], pivot[1] + z - math.sin(th) * rx + math.cos(th) * rz, atol=1e-9)
    assert np.array_equal(pos[:, 1], ref[:, 1])
    # velocity and acceleration: central differences of the positions
    pm, _ = _walls(RigidState(mo, pivot, t - h), ref)
    pp, _ = _walls(RigidState(mo, pivot, t + h), ref)
    assert np.max(np.abs(vel - (pp - pm) / (2 * h))) < 1e-5
    acc = (pp - 2 * pos + pm) / (h * h)
    a = np.array([rigid_acceleration(*rig.accel, px, pz) for px, pz in pos[:, [0, 2]]])
    assert np.max(np.abs(a - acc[:, [0, 2]])) < 2e-3 * max(1.0, np.max(np.abs(acc)))
    # to_tank inverts the motion, rotate turns a tank-frame vector with it
    assert np.allclose(rig.to_tank(pos), ref, atol=1e-12)
    f = np.array([1.0, 0.0, 0.0])
    assert np.allclose(rig.rotate(f), [math.cos(th), 0.0, -math.sin(th)])


def test_a_sway_moves_the_walls_as_before():
    mo = SineMotion(0.015, 1.2)
    rig = RigidState(mo, [0.3, 0.4], 0.37)  # a pivot without pitch changes nothing
    x, v, a = mo.state(0.37)
    assert rig.walls == (x - mo.x0, 0.0, v, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    assert rig.accel == (a, 0.0, 0.0, 0.0, x - mo.x0, 0.0)
    ref = np.random.default_rng(1).uniform(-0.2, 0.2, (20, 3))
    pos, vel = _walls(rig, ref)
    assert np.array_equal(pos[:, 0], ref[:, 0] + (x - mo.x0)) and np.array_equal(pos[:, 2], ref[:, 2])
    assert np.all(vel[:, 0] == v) and np.all(vel[:, 2] == 0.0)
    assert rigid_acceleration(*rig.accel, 0.1, -0.2) == (a, 0.0)


def _tilt_table(path, deg=4.0, ramp=1.0, t_end=2.5):
    rows = ["t,x,pitch"]
    for i in range(int(round(t_end / 0.005)) + 1):
        t = i * 0.005
        th = deg * 0.5 * (1 - math.cos(math.pi * t / ramp)) if t < ramp else deg
        rows.append(f"{t!r},0,{th!r}")
    path.write_text("\n".join(rows) + "\n")


def _surface_slope(pos):
    """Slope of the line through the top particle of each 2 l0 (20 mm) column (|x| < 0.4 m)."""
    cols = np.floor(pos[:, 0] / 0.04).astype(int)
    tops = np.array([[pos[cols == k, 0].mean(), pos[cols == k, 2].max()] for k in np.unique(cols)
                     if np.sum(cols == k) > 3 and abs(k * 0.04) < 0.4])
    return np.polyfit(tops[:, 0], tops[:, 1], 1)[0]


@pytest.mark.parametrize("scheme", ["paper_collision", "corrected_ops"])
def test_tilted_tank_at_rest_carries_the_weight_straight_down_with_a_level_surface(tmp_path, scheme):
    """box_sway (1 m x 0.3 m water), 20 mm, tilted 0 -> 4 degrees over 1.5 s about the floor's centre,
    held to 3 s; means over 2-3 s (the tilt leaves a small first-mode slosh, period 1.3 s).
    Measured (paper_collision / corrected_ops): Fx / W -0.02 / -0.07 %, Fz / W -1.000 / -0.998 (the wall
    integral of paper_collision -1.038, its known bias at 20 mm; untilted normals would put W sin 4 deg
    = 7 % of W into its Fx); mean surface slope in the inertial frame 0.002 / -0.005 of tan 4 deg;
    tank-fixed gauges 0.6 m apart differ by 46.0 / 42.3 mm against 0.6 tan 4 deg = 42.0 mm."""
    table = tmp_path / "tilt.csv"
    _tilt_table(table, ramp=1.5, t_end=3.0)
    cfg = resolve_config("box_sway", [{"mps": {"dx": 0.02, "scheme": scheme},
                                       "motion": {"kind": "table", "table": str(table), "pivot": [0.0, -0.15]},
                                       "time": {"t_end": 3.0, "output_interval": 0.0},
                                       "output": {"gauges": [[-0.3], [0.3]]}}])
    sim = Simulation(cfg)
    from mps.outputs import GaugesCsv

    gauges = GaugesCsv(sim)
    W = sim.liquid_mass * cfg.fluid.g
    f, fw, slopes, dz = [], [], [], []
    k = 0
    while sim.t < 3.0 - 1e-9:
        info = advance(sim.backend, sim.state, cfg, sim.t)
        sim.t = info.t
        k += 1
        if sim.t > 2.0:
            f.append(info.force * sim.scale)
            fw.append(info.force_wall_pressure * sim.scale)
            if k % 50 == 0:
                slopes.append(_surface_slope(sim.state.pos[sim.state.ptype == FLUID]))
                z = gauges.elevations(sim, info.x_tank, sim.t)
                dz.append(z[1] - z[0])
    for col in (np.mean(f, axis=0), np.mean(fw, axis=0)):
        assert abs(col[0]) < 0.01 * W, (col, W)
        assert abs(-col[2] / W - 1) < 0.015 * (1 if scheme == "corrected_ops" else 3), (col, W)
    tilt = math.tan(math.radians(4.0))
    print(scheme, "F/W", np.mean(f, axis=0) / W, "Fw/W", np.mean(fw, axis=0) / W, "slope/tan", np.mean(slopes) / tilt,
          "gauge dz", np.mean(dz), "expected", 0.6 * tilt)
    assert abs(np.mean(slopes)) < 0.1 * tilt, slopes
    assert abs(np.mean(dz) - 0.6 * tilt) < 0.5 * cfg.mps.dx, dz


def test_heaved_liquid_feels_the_vertical_acceleration(tmp_path):
    """z = c (1 - cos W t), c = 5 mm, W = 4 pi rad/s, 2D cylinder, 20 mm, 1 s: a least-squares fit of
    Fz = -W_l (k0 + k1 z''/g) over t > 0.1 s gives k0 1.0005, k1 0.993 (measured; expected 1, 1)."""
    c, Wr = 0.005, 2 * math.pi * 2.0
    t = np.linspace(0.0, 1.0, 201)
    table = tmp_path / "heave.csv"
    table.write_text("t,x,z\n" + "".join(f"{float(a)!r},0.0,{c * (1 - math.cos(Wr * a))!r}\n" for a in t))
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.02}, "motion": {"kind": "table", "table": str(table)},
                                               "time": {"t_end": 1.0, "output_interval": 0.0}}])
    sim = Simulation(cfg)
    Wl = sim.liquid_mass * cfg.fluid.g
    ts, fz, fx = [], [], []
    while sim.t < 1.0 - 1e-9:
        info = advance(sim.backend, sim.state, cfg, sim.t)
        sim.t = info.t
        ts.append(sim.t)
        fz.append(info.force[2] * sim.scale)
        fx.append(info.force[0] * sim.scale)
    ts, fz, fx = map(np.array, (ts, fz, fx))
    m = ts > 0.1
    zdd = c * Wr * Wr * np.cos(Wr * ts[m])
    k0, k1 = np.linalg.lstsq(np.vstack([-Wl * np.ones(m.sum()), -Wl * zdd / cfg.fluid.g]).T, fz[m], rcond=None)[0]
    assert abs(k0 - 1) < 0.01 and abs(k1 - 1) < 0.05, (k0, k1)
    assert np.abs(np.mean(fx[m])) < 0.005 * Wl
