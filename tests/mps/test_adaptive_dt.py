"""The adaptive time step (issue 12, item 1): its limits, the stages following dt, the end of the
run, the dt_min failure and the configuration errors.  (Resume byte-identity with an adaptive
step: tests/robustness/test_mps_restart.py.)"""
import math

import numpy as np
import pytest

from mps.config import ConfigError
from mps.run import RunError, Simulation, resolve_config
from mps.step import adaptive_dt, last_steps, with_dt

ADAPTIVE = {"mps": {"dt_mode": "adaptive"}, "time": {"output_interval": 0.0}}


def test_limits():
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive"}}])
    # automatic dt_max: twice the fixed rule (1 ms), capped by the fixed step's own limit 0.2 l0 / u_ref
    assert cfg.dt_max == pytest.approx(0.2 * 0.01 / cfg.velocity_scale) and cfg.dt_min == pytest.approx(5e-6)
    assert resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive", "courant_max": 0.5}}]
                          ).dt_max == pytest.approx(0.001)
    # slow flow: dt_max; fast flow: Courant 0.2 l0 / u
    assert adaptive_dt(cfg, 0.0, 0.0) == (pytest.approx(cfg.dt_max), "dt_max")
    dt, name = adaptive_dt(cfg, 4.0, 0.0)
    assert name == "courant" and dt == pytest.approx(0.2 * 0.01 / 4.0)
    # the tank speed counts when the liquid is slower (t = 0, impulsive start: A omega)
    slow = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive", "dt_max": 1.0}}])
    v0 = 0.015 * 2 * math.pi * 1.2
    assert adaptive_dt(slow, 0.0, 0.0) == (pytest.approx(0.2 * 0.01 / v0), "courant")
    # the collision limit binds when the Courant number allowed is above collision_distance / 2
    c = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive", "courant_max": 0.9}}])
    assert adaptive_dt(c, 8.0, 0.0) == (pytest.approx(0.8 * 0.01 / 16.0), "collision")
    # a viscous liquid: dt <= 0.125 l0^2 / nu
    v = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive"}, "fluid": {"nu": 0.02}}])
    assert adaptive_dt(v, 0.1, 0.0) == (pytest.approx(0.125 * 1e-4 / 0.02), "viscous")


def test_last_steps_land_on_t_end_without_a_sliver():
    assert last_steps(0.01, 1.0) == 0.01
    assert last_steps(0.01, 0.01) == 0.01
    assert last_steps(0.01, 0.004) == 0.004
    assert last_steps(0.01, 0.015) == pytest.approx(0.0075)


def test_every_dt_dependent_constant_follows_dt():
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03, "shift": "fickian", "shift_coef": 0.02}}, ADAPTIVE])
    sim = Simulation(cfg)
    prm = with_dt(sim.prm, 0.5 * sim.prm.dt)
    assert with_dt(sim.prm, sim.prm.dt) is sim.prm  # the fixed step: the same object, nothing changes
    sim.backend.set_params(sim.state, prm)
    assert sim.state.prm.dt == sim.state.c.dt == 0.5 * sim.prm.dt
    assert sim.state.c.shift_coef == pytest.approx(0.01)  # per step: the rate per unit time is kept
    assert sim.state.c.rho == sim.prm.rho and sim.state.c.n0 == sim.prm.n0


def test_adaptive_run_ends_at_t_end_and_reports_its_steps():
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "time": {"t_end": 1.0}}, ADAPTIVE])
    res = Simulation(cfg).run(None, progress=False)
    s = res.summary
    assert s["status"] == "completed" and s["t_reached_s"] == pytest.approx(1.0, abs=1e-12)
    a = s["adaptive_dt"]
    assert cfg.dt < a["dt_min_s"] <= a["dt_max_s"] <= cfg.dt_max * (1 + 1e-12)
    assert s["steps"] == sum(a["steps_by_limit"].values()) < 1.0 / cfg.dt
    assert np.all(np.diff(res.times) > 0) and res.times[-1] == pytest.approx(1.0, abs=1e-12)


def test_dt_min_stops_the_run_with_a_clear_message():
    # at 1.2 Hz, dx = 3 cm, courant_max 0.05: the Courant limit falls below dt_min = 5 ms once a fluid
    # particle passes 0.3 m/s (the liquid reaches 0.9-1.5 m/s; with the default courant_max 0.2 the test
    # needed 1.2 m/s, which only a splash gave, and a round-off change of the PPE solve removed it)
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03, "dt_min": 0.005, "dt_max": 0.006, "courant_max": 0.05},
                                              "time": {"t_end": 3.0}},
                                             ADAPTIVE])
    with pytest.raises(RunError, match=r"^adaptive time step .* s \(courant limit, fluid speed .* m/s\) below "
                                       r"mps.dt_min = 0.005 s at step \d+, t = .*: the flow is diverging"):
        Simulation(cfg).run(None, progress=False)


@pytest.mark.parametrize("over, key", [
    ({"mps": {"dt_mode": "variable"}}, "mps.dt_mode"),
    ({"mps": {"dt_mode": "adaptive", "dt_max": -1.0}}, "mps.dt_max"),
    ({"mps": {"dt_mode": "adaptive", "dt_min": 0.01, "dt_max": 0.001}}, "mps.dt_min"),
])
def test_bad_adaptive_settings_name_the_key(over, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        resolve_config("cylinder_sway_2d", [over])
