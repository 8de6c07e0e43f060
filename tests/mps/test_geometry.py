"""Initial layouts of the cylinder (mps.cases.geometry): the fluid lattice holds the tank's water and the
wall layers close the wetted boundary, at spacings that do not divide the tank (no run needed).

Measured with this file's functions at this commit (fixed lattice, 2bb0ca1 and 94f167a):
* 2D water of the lattice against pi R^2 / 2: -0.40 % at l0 = 20 and 30 mm, -1.09 % at 10 mm.  Before
  2bb0ca1 (whole cells only): -4.1 %, -8.7 %, -1.1 %.
* 3D, largest distance from a point of the wetted tank boundary to the nearest wall or dummy particle,
  over l0 = 49.5, 45, 40, 35.7 mm (L / l0 = 19.0, 20.9, 23.5, 26.3; R / l0 not integer): lateral
  wall 0.848-0.860 l0, end caps 0.867-0.945 l0 (a flat wall layer l0/2 outside with spacing l0 gives
  sqrt(3)/2 = 0.866 l0).  With the end-cap hole of 2bb0ca1's parent the caps reach 1.07-1.12 l0; with the
  1.5 l0 gap of 94f167a's parent (fluid y layers at +-(i + 1/2) l0) the lateral wall reaches 0.99-1.01 l0.
"""
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from mps.cases import get_case
from mps.run import resolve_config


def _layout(case, dx, dim):
    cfg = resolve_config(case, [{"mps": {"dx": dx, "dim": dim}}])
    return cfg, get_case(cfg.case).build(cfg)


@pytest.mark.parametrize("dx", [0.02, 0.03, 0.01])
def test_2d_lattice_holds_the_tanks_water(dx):
    cfg, lay = _layout("cylinder_sway_2d", dx, 2)
    R = cfg.tank.radius
    assert cfg.tank.fill == 0.5
    deficit = len(lay.fluid) * dx * dx / (math.pi * R * R / 2) - 1
    assert abs(deficit) < 0.025, deficit  # measured -0.40 % / -1.09 %; whole cells only: -4.1 % at 20 mm


def _boundary_gaps(dx):
    """Largest distance / l0 from sampled points of the wetted lateral wall and of the two end caps
    (below the still level) to the nearest wall or dummy particle."""
    cfg, lay = _layout("cylinder_sway", dx, 3)
    R, L = cfg.tank.radius, cfg.tank.length
    z_still = -R + 2 * R * cfg.tank.fill
    rng = np.random.default_rng(0)
    n = 100_000
    th = rng.uniform(-math.pi, math.pi, n)
    lateral = np.column_stack([R * np.sin(th), rng.uniform(-L / 2, L / 2, n), -R * np.cos(th)])
    r, ph = R * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * math.pi, n)
    cap = np.column_stack([r * np.cos(ph), np.full(n, L / 2), r * np.sin(ph)])
    tree = cKDTree(lay.wall)
    out = {}
    for name, pts in (("lateral", lateral), ("cap+", cap), ("cap-", cap * [1, -1, 1])):
        pts = pts[pts[:, 2] < z_still]
        out[name] = float(tree.query(pts)[0].max()) / dx
    inside = (np.hypot(lay.fluid[:, 0], lay.fluid[:, 2]) < R) & (np.abs(lay.fluid[:, 1]) < L / 2)
    return out, bool(inside.all())


@pytest.mark.parametrize("dx", [0.0495, 0.045, 0.04, 0.0357])
def test_3d_walls_close_the_wetted_boundary(dx):
    gaps, inside = _boundary_gaps(dx)
    assert inside
    assert gaps["lateral"] < 0.9, gaps   # measured <= 0.860 l0; the 94f167a gap: 0.99-1.01 l0
    assert gaps["cap+"] < 0.97 and gaps["cap-"] < 0.97, gaps   # measured <= 0.945 l0; 2bb0ca1 hole: >= 1.07 l0
