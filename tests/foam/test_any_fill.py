"""The VOF tank holds its liquid at rest at any fill (issue 13, "Any fill, too").

Two causes made a castellated tank away from half full move at rest on v1912 (measured on the 10 mm
mesh, fill 0.25, 0.5 s: max Courant 0.116), each fixed and checked here:

- p_rgh = p - rho g . x jumps by (rho_w - rho_a) g z_w across a still level z_w != 0, so the uniform
  initial p_rgh is not the rest state and the first, tolerance-limited solves leave air currents
  (max Courant 0.0046 with sigma = 0).  Fix: ``constant/hRef`` = z_w (p_rgh uniform at rest).
- a stair step of the wall next to the water line gives the interface cells a wall face above or
  below, where the interface normal drops to zero: a curvature on a flat surface and a surface-tension
  current.  Fix: ``mesh.level_contact_rows``.
With both, the max Courant number at rest is 3e-14 to 6e-13 at fills 0.15-0.85.
"""
import numpy as np
import pytest

from foam_cases import config, mesh, openfoam, results, runner

R, L = 0.235, 0.94


@pytest.mark.parametrize("fill", [0.15, 0.25, 0.5, 0.7, 0.85])
@pytest.mark.parametrize("h", [0.01, 0.005])
def test_interface_rows_have_fluid_above_and_below(fill, h):
    """Every cell of the two rows either side of the still level has a fluid cell above and below it
    (no wall face there), and both rows hold the same cells."""
    z_w = R * (2 * fill - 1)
    xs, zs = mesh.grid_lines(R, z_w, h)
    m = mesh.level_contact_rows(mesh.section_mask(R, xs, zs), zs, z_w)
    k = int(np.argmin(np.abs(zs - z_w)))
    assert zs[k] == pytest.approx(z_w, abs=1e-12)
    assert np.array_equal(m[:, k - 1], m[:, k]) and m[:, k].sum() > 0
    for r in (k - 1, k):
        assert np.all(m[m[:, r], r - 1]) and np.all(m[m[:, r], r + 1])
    # nothing else changed, and no cell was added outside the circle
    m0 = mesh.section_mask(R, xs, zs)
    others = [c for c in range(m.shape[1]) if c not in (k - 1, k)]
    assert np.array_equal(m[:, others], m0[:, others]) and not np.any(m & ~m0)


def test_half_full_mesh_is_unchanged():
    """At fill 0.5 the rows around z = 0 are equal already: the 10 mm mesh keeps its 1,716 cells."""
    assert mesh.castellated(R, L, 0.5, 0.01, 2).n_cells == 1716




@pytest.mark.parametrize("fill", [0.25, 0.5, 0.7])
@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_tank_at_rest_at_any_fill(tmp_path, fill):
    """0.5 s at rest, 10 mm 2D mesh (about 5 s each): the smoke test passes, the max Courant number of
    the run stays below 1e-9 (the smoke limit is 1e-6; measured 3e-14 to 4e-13) and the vertical force is
    the weight of the fluid in the mesh (water + air, rho_air = 1) within 1e-6 (measured <= 6e-9, fills
    0.15-0.85)."""
    cfg = config.from_dict({"case": "hydrostatic_cylinder_2d", "tank": {"fill": fill}, "time": {"t_end": 0.5},
                            "foam": {"vtk": False}})
    out = tmp_path / "run"
    s = runner.run(cfg, out, argv=["pytest", f"fill={fill}"], log=lambda *_: None)
    assert s["status"] == "completed" and s["smoke_test"]["passed"] is True
    st = results.log_stats(out / "case" / "log.interFoam")
    assert st["completed"] and st["time_steps"] > 50
    assert st["courant_max"] < 1e-9, st["courant_max"]
    f = np.loadtxt(out / "forces.csv", delimiter=",", skiprows=1)
    h = cfg.cell_size
    area = s["cells"] * h * h
    water = s["liquid_mass_mesh_kg"] * cfg.fluid.g
    air = cfg.foam.rho_air * (area * L - s["liquid_mass_mesh_kg"] / cfg.fluid.rho) * cfg.fluid.g
    weight = water + air
    assert np.all(np.abs(f[1:, 4] + weight) < 1e-6 * weight), (f[1:, 4].min(), f[1:, 4].max(), -weight)
    assert np.all(np.abs(f[1:, 2]) < 1e-9 * weight)


@pytest.mark.openfoam
@pytest.mark.skipif(openfoam.find() is None, reason="OpenFOAM (interFoam) not found")
def test_failed_smoke_test_on_castellated_mesh_does_not_suggest_it(tmp_path):
    """A castellated mesh that fails the smoke test (here forced by a limit below round-off) is not told
    to try --mesh castellated; the message names the fill and cell size and what to try."""
    cfg = config.from_dict({"case": "hydrostatic_cylinder_2d", "tank": {"fill": 0.25}, "time": {"t_end": 0.1},
                            "foam": {"vtk": False, "smoke_t_end": 0.05, "smoke_max_co": 1e-30}})
    with pytest.raises(runner.SmokeTestFailed) as e:
        runner.run(cfg, tmp_path / "run", argv=["pytest"], log=lambda *_: None)
    msg = str(e.value).splitlines()[0]
    assert "castellated mesh" in msg and "--mesh castellated" not in msg
    assert "fill 0.25" in msg and "foam.cell_size" in msg
