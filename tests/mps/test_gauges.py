"""Wave gauges of the MPS run (issue 13 part 2): gauges.csv from the particles, tank coordinates."""
import math

import numpy as np
import pytest

from mps.config import ConfigError
from mps.diagnostics.gauges import surface_elevation
from mps.run import resolve_config, run_case


def test_surface_elevation_on_a_lattice_with_a_drop_and_a_moved_tank():
    l0 = 0.01
    xs = np.arange(-0.2, 0.2 + 1e-9, l0)
    zs = np.arange(-0.1 + 0.5 * l0, 0.0, l0)  # still level z = 0: top row at -l0 / 2
    X, Z = np.meshgrid(xs, zs)
    pos = np.column_stack([X.ravel(), np.zeros(X.size), Z.ravel()])
    drop = np.array([[0.05, 0.0, 0.08]])  # 8 cm above the surface, air below it
    pos = np.vstack([pos, drop])
    z = surface_elevation(pos, [(0.0, 0.0), (0.05, 0.0), (0.3, 0.0)], l0, 2)
    assert z[0] == pytest.approx(0.0, abs=1e-12) and z[1] == pytest.approx(0.0, abs=1e-12)  # the drop is not the surface
    assert math.isnan(z[2])  # no liquid under x = 0.3 m
    # the tank (and the liquid with it) moved 3 cm: a gauge at tank x = 0.18 still sees liquid, one at -0.2 none
    moved = pos + [0.03, 0.0, 0.0]
    zm = surface_elevation(moved, [(0.18, 0.0), (-0.215, 0.0)], l0, 2, x_offset=0.03)
    assert zm[0] == pytest.approx(0.0, abs=1e-12) and math.isnan(zm[1])


def test_gauges_read_the_still_level_at_rest(tmp_path):
    """Hydrostatic cylinder, 2D, l0 = 0.02 m, 0.5 s: the still level z = 0 (half full) within half a
    spacing at every step, at the centre and near both walls."""
    cfg = resolve_config("hydrostatic_cylinder", [{"mps": {"dx": 0.02}, "time": {"t_end": 0.5, "output_interval": 0.0},
                                                   "output": {"gauges": [0.0, [0.1], -0.15]}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    path = res.run_dir / "gauges.csv"
    assert path.read_text().splitlines()[0] == "t,z_0,z_1,z_2"
    g = np.loadtxt(path, delimiter=",", skiprows=1)
    assert g.shape == (round(0.5 / cfg.dt), 4)
    assert np.all(np.isfinite(g)) and np.all(np.abs(g[:, 1:]) <= 0.5 * cfg.mps.dx), np.abs(g[:, 1:]).max()


@pytest.mark.parametrize("gauges, words", [
    ([[0.3]], ["output.gauges x", "|x| < 0.235"]),
    ([[0.1, 0.2]], ["output.gauges y", "0 in a 2D case"]),
    ([["a"]], ["output.gauges entry", "x or [x] or [x, y]"]),
    (0.1, ["output.gauges", "expected a list"]),
])
def test_bad_gauges_are_refused(gauges, words):
    with pytest.raises(ConfigError) as e:
        resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "output": {"gauges": gauges}}])
    for w in words:
        assert w in str(e.value)


def test_surface_elevation_in_3d_reads_its_own_y_strip():
    """3D: a gauge at (x, y) sees only the particles within l0 of it in x and in y (a surface tilted
    along y here, z_s = 0.1 y): within half a spacing; without the y strip (the 2D rule) the gauge at
    y = -0.05 m would read the top at y = 0.1 m instead, 15 mm off."""
    l0 = 0.01
    g = np.arange(-0.1, 0.1 + 1e-9, l0)
    X, Y, Z = np.meshgrid(g, g, np.arange(-0.1 + 0.5 * l0, 0.06, l0), indexing="ij")
    keep = Z < 0.1 * Y  # the lattice sites inside the liquid: the top one within l0 below the level
    pos = np.column_stack([X[keep], Y[keep], Z[keep]])
    for yg in (-0.05, 0.0, 0.08):
        z = surface_elevation(pos, [(0.02, yg)], l0, 3)[0]
        assert abs(z - 0.1 * yg) <= 0.5 * l0 + 1e-12, (yg, z)
    assert surface_elevation(pos, [(0.02, -0.05)], l0, 2)[0] - 0.1 * -0.05 > l0
