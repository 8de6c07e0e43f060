"""The rectangular tank in foam_cases: the Cartesian box mesh, the box cases' configuration, and the
box's natural frequency (issue 13, "Tests": omega^2 = g k tanh(k h)) from a coarse free decay."""
import math

import numpy as np
import pytest

from compare import metrics
from compare.natural import box_frequency
from foam_cases import config, mesh, openfoam, runner
from mps.physics.motion import stop_instant
from sloshcase.config import ConfigError

from .test_mesh import boundary_faces, patch_faces


@pytest.mark.parametrize("fill, h", [(0.5, 0.02), (0.6 / 1.15, 0.02), (0.3, 0.013)])
def test_box_mesh(fill, h):
    W, H = 1.0, 0.6
    m = mesh.box(W, H, 0.1, fill, h, 2)
    assert set(patch_faces(m)) == boundary_faces(m) and len(patch_faces(m)) == len(set(patch_faces(m)))
    z_w = -H / 2 + fill * H
    assert np.any(np.isclose(m.nodes[:, 2], z_w, atol=1e-12))  # a grid line on the still level
    assert m.nodes[:, 0].min() == pytest.approx(-W / 2) and m.nodes[:, 0].max() == pytest.approx(W / 2)
    assert m.nodes[:, 2].min() == pytest.approx(-H / 2) and m.nodes[:, 2].max() == pytest.approx(H / 2)
    assert m.liquid_area == pytest.approx(W * fill * H, rel=1e-12) and m.area == pytest.approx(W * H, rel=1e-12)
    dz = np.diff(np.unique(m.nodes[:, 2].round(12)))
    assert dz.max() < 1.5 * h and dz.min() > 0.5 * h


def test_box_cases_configuration():
    cfg = config.from_dict({"case": "box_sway_2d"})
    assert cfg.tank.shape == "box" and cfg.z_water == pytest.approx(0.0) and cfg.liquid_area == pytest.approx(0.3)
    f = config.from_dict({"case": "faltinsen_2000_2d"})
    assert (f.tank.width, f.tank.height, f.tank.depth) == pytest.approx((1.73, 1.15, 0.6))
    assert f.motion.amplitude == 0.032 and 1 / f.motion.frequency == pytest.approx(1.3)
    assert f.gauges == ((pytest.approx(-0.815), 0.0), (pytest.approx(0.815), 0.0))
    assert f.motion.phase == pytest.approx(math.pi / 2)  # from rest at a crest
    assert f.z_water == pytest.approx(0.025)


@pytest.mark.parametrize("d, key", [
    ({"case": "box_sway_2d", "tank": {"shape": "cylinder"}}, "tank.shape"),
    ({"case": "cylinder_sway_2d", "tank": {"shape": "box"}}, "tank.shape"),
    ({"case": "box_sway_2d", "foam": {"mesh": "ogrid"}}, "foam.mesh"),
    ({"case": "box_sway_2d", "output": {"probes": [[0.6, 0.0, 0.0]]}}, "output.probes"),
    ({"case": "box_sway_2d", "foam": {"cell_size": 0.1}}, "foam.cell_size"),
])
def test_box_bad_input_names_the_key(d, key):
    with pytest.raises(ConfigError) as e:
        config.from_dict(d)
    assert key in str(e.value) and "\n" not in str(e.value)


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_box_natural_frequency_vof(tmp_path):
    """box_sway_2d (width 1 m, water 0.3 m) at 20 mm cells (1,500 cells, about 25 s): 0.7 Hz, A = 10 mm,
    0.5 s ramp, stopped at the first crest after 1 s (t_s = 1.071 s), free to 6 s.  Linear theory
    f_1 = 0.7582 Hz.  Pass: f of Fx after t_s + T_1/2 within 2 % of f_1 and zeta below 0.015 (the
    cylinder's free-decay criteria, tests/mps/test_linear_physics.py).  Measured: f = 0.7580 Hz (-0.02 %),
    zeta = -0.0001 (undamped within the fit)."""
    f, ramp, stop = 0.7, 0.5, 1.0
    cfg = config.from_dict({"case": "box_sway_2d", "foam": {"cell_size": 0.02, "vtk": False},
                            "motion": {"frequency": f, "ramp_time": ramp, "stop_time": stop}, "time": {"t_end": 6.0}})
    out = tmp_path / "run"
    s = runner.run(cfg, out, argv=["pytest"], log=lambda *_: None)
    assert s["status"] == "completed" and s["smoke_test"]["passed"] is True
    d = np.loadtxt(out / "forces.csv", delimiter=",", skiprows=1)
    f1 = box_frequency(cfg.tank.width, cfg.tank.depth, cfg.fluid.g)
    assert f1 == pytest.approx(0.7582, abs=1e-4)
    ts = stop_instant(stop, f, ramp)
    r = metrics.free_decay(d[:, 0], d[:, 2], ts + 0.5 / f1, f1)
    assert abs(r.frequency / f1 - 1) < 0.02 and r.damping_ratio < 0.015, (r.frequency, f1, r.damping_ratio)
    # the box holds its water: at rest before the start, Fz = -(weight of water + air) of the mesh
    weight = (cfg.fluid.rho * 0.3 + cfg.foam.rho_air * 0.3) * cfg.tank.length * cfg.fluid.g
    assert d[1, 4] == pytest.approx(-weight, rel=1e-3)
