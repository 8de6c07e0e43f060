"""Castellated and O-grid meshes: counts, patches, closedness, the water line, the MSH file."""
import math
from collections import Counter

import numpy as np
import pytest

from foam_cases import mesh

R, L = 0.235, 0.94
FACES = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))


def boundary_faces(m):
    """Faces of the hexahedra used by exactly one cell (sorted node tuples)."""
    c = Counter()
    for hexa in m.hexes:
        for f in FACES:
            c[tuple(sorted(hexa[list(f)]))] += 1
    assert max(c.values()) == 2, "a face shared by more than two cells"
    return {f for f, n in c.items() if n == 1}


def patch_faces(m):
    out = []
    for faces in m.patches.values():
        out += [tuple(sorted(f)) for f in faces]
    return out


@pytest.mark.parametrize("h, cells", [(0.010, 1716), (0.005, 6948), (0.0025, 27768)])
def test_castellated_2d_counts(h, cells):
    # 6,948 and 27,768 are the counts measured on these machines (shared/notes/openfoam-v1912.md)
    m = mesh.castellated(R, L, 0.5, h, 2)
    assert m.n_cells == cells == m.cells_per_section
    assert set(m.patches) == {"walls", "front", "back"}
    assert len(m.patches["front"]) == len(m.patches["back"]) == cells
    assert m.thickness == pytest.approx(h)


def test_castellated_2d_is_closed_and_patches_cover_the_boundary():
    m = mesh.castellated(R, L, 0.5, 0.01, 2)
    pf = patch_faces(m)
    assert len(pf) == len(set(pf))
    assert set(pf) == boundary_faces(m)


def test_castellated_geometry():
    m = mesh.castellated(R, L, 0.5, 0.01, 2)
    centres = m.nodes[m.hexes].mean(axis=1)
    assert np.all(np.hypot(centres[:, 0], centres[:, 2]) < R)
    # symmetric about x = 0, every cell face axis-aligned (orthogonal mesh)
    xs = np.sort(centres[:, 0])
    assert np.allclose(xs, -xs[::-1])
    d = m.nodes[m.hexes[:, 1]] - m.nodes[m.hexes[:, 0]]
    assert np.allclose(d[:, 1:], 0) and np.all(d[:, 0] > 0)
    # the still-water level is a grid line, for any fill
    for fill in (0.5, 0.3, 0.77):
        mm = mesh.castellated(R, L, fill, 0.01, 2)
        zw = R * (2 * fill - 1)
        assert np.any(np.isclose(mm.nodes[:, 2], zw, atol=1e-12))
    # the pRef point is a cell centre in the air
    ref = np.array(m.ref_point)
    assert np.min(np.linalg.norm(centres - ref, axis=1)) < 1e-12 and ref[2] > 0


def test_castellated_liquid_area_converges():
    exact = math.pi * R * R / 2
    errs = [abs(mesh.castellated(R, L, 0.5, h, 2).liquid_area / exact - 1) for h in (0.01, 0.005, 0.0025)]
    assert errs[0] < 0.02 and errs[2] < errs[0]


def test_castellated_3d():
    m = mesh.castellated(R, L, 0.5, 0.02, 3)
    assert set(m.patches) == {"walls"}
    ny = round(L / 0.02)
    assert m.n_cells == m.cells_per_section * ny
    assert m.thickness == pytest.approx(L)
    assert m.nodes[:, 1].min() == pytest.approx(-L / 2) and m.nodes[:, 1].max() == pytest.approx(L / 2)
    assert set(patch_faces(m)) == boundary_faces(m)


def test_ogrid_2d():
    m = mesh.ogrid(R, L, 0.5, 0.02, 2)
    assert set(m.patches) == {"walls", "front", "back"}
    assert len(m.patches["front"]) == m.n_cells
    assert set(patch_faces(m)) == boundary_faces(m)
    r = np.hypot(m.nodes[:, 0], m.nodes[:, 2])
    assert r.max() == pytest.approx(R, rel=1e-9)
    assert m.area == pytest.approx(math.pi * R * R, rel=0.01)
    assert m.liquid_area == pytest.approx(m.area / 2, rel=1e-9)


def test_write_msh_22_readable(tmp_path):
    import meshio  # a hard dependency (pyproject): a broken install must fail, not skip

    m = mesh.castellated(R, L, 0.5, 0.02, 2)
    f = tmp_path / "tank.msh"
    mesh.write_msh(m, f)
    assert f.read_text().startswith("$MeshFormat\n2.2 0 8")
    back = meshio.read(f)
    assert sum(len(c.data) for c in back.cells if c.type == "hexahedron") == m.n_cells
    assert {"walls", "front", "back", "fluid"} <= set(back.field_data)
