"""Slow tier (``make test-all``): a 3D run of a few simulated seconds, where the default run has 0.02 s
smoke runs only.  cylinder_sway, l0 = 49.5 mm (L / l0 = 19: odd, R / l0 = 4.75: not integer, the
spacings that opened the end-cap holes of 2bb0ca1's and 94f167a's parents), 1.2 Hz, impulsive
start, 2 s (measured values in the assertions; `mps run cylinder_sway --dx 0.0495 --freq 1.2
--t-end 2 --set time.output_interval=0.5`)."""
import json

import meshio
import numpy as np
import pytest

from mps.run import resolve_config, run_case

pytestmark = pytest.mark.slow
# measured: every fluid particle stays >= 10.2 mm inside the physical wall and the end caps (0.21 l0;
# 24.75 mm at t = 0), the 722 fluid particles all stay, mean Fz after 0.1 s = particle weight +0.13 %
MARGIN, FZ_TOL = 0.005, 0.005


def test_3d_sway_keeps_its_liquid(tmp_path):
    cfg = resolve_config("cylinder_sway", [{"mps": {"dx": 0.0495}, "motion": {"frequency": 1.2},
                                            "time": {"t_end": 2.0, "output_interval": 0.5}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    assert res.summary["status"] == "completed"
    R, L = cfg.tank.radius, cfg.tank.length
    snaps = sorted((res.run_dir / "snapshots").glob("*.vtu"))
    assert len(snaps) == 5
    n0 = None
    for f in snaps:
        m = meshio.read(f)
        ty = np.asarray(m.point_data["type"]).ravel()
        fl, wall = m.points[ty == 0], m.points[ty != 0]
        x_tank = wall[:, 0].mean()          # the walls are symmetric about the tank axis
        n0 = n0 or len(fl)
        assert len(fl) == n0
        r = np.hypot(fl[:, 0] - x_tank, fl[:, 2])
        assert r.max() < R - MARGIN and np.abs(fl[:, 1]).max() < L / 2 - MARGIN, (f.name, r.max(), np.abs(fl[:, 1]).max())
    d = np.loadtxt(res.run_dir / "forces.csv", delimiter=",", skiprows=1)
    late = d[:, 0] > 0.1
    w = res.summary["liquid_mass_kg"] * cfg.fluid.g
    assert abs(-d[late, 4].mean() / w - 1) < FZ_TOL, -d[late, 4].mean() / w
