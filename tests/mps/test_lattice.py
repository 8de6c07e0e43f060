"""Kernel (eq. 3), n0 and lambda (eq. 6) against direct lattice sums, 2D and 3D."""
import itertools
import math

import numpy as np
import pytest

from mps.physics.kernels import weight
from mps.physics.lattice import LatticeConstants, lambda0, number_density0, surface_fmag0


def test_kernel_values():
    re = 2.1
    assert weight(0.0, re) == pytest.approx(1 / 0.15 - 1)  # finite at r = 0
    assert weight(re, re) == 0.0 and weight(3.0, re) == 0.0
    r = 1.0
    assert weight(r, re) == pytest.approx(re / (0.85 * r + 0.15 * re) - 1)
    # continuous at re and decreasing
    assert weight(re * (1 - 1e-9), re) == pytest.approx(0.0, abs=1e-8)
    rs = np.linspace(0, re, 50, endpoint=False)
    assert np.all(np.diff([weight(x, re) for x in rs]) < 0)


def _brute(dim, l0, re):
    """Independent double loop over integer lattice points."""
    k = int(math.ceil(re / l0)) + 1
    n = lam_num = 0.0
    for c in itertools.product(range(-k, k + 1), repeat=dim):
        r = l0 * math.sqrt(sum(x * x for x in c))
        if 0 < r < re:
            w = re / (0.85 * r + 0.15 * re) - 1
            n += w
            lam_num += w * r * r
    return n, lam_num / n


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("re_l0", [2.1, 3.1, 4.0])
def test_n0_lambda_match_direct_sums(dim, re_l0):
    l0 = 0.01
    n, lam = _brute(dim, l0, re_l0 * l0)
    assert number_density0(dim, l0, re_l0 * l0) == pytest.approx(n, rel=1e-13)
    assert lambda0(dim, l0, re_l0 * l0) == pytest.approx(lam, rel=1e-13)
    # n0 does not depend on l0 (the kernel is a function of r / re), lambda scales with l0^2
    assert number_density0(dim, 0.005, re_l0 * 0.005) == pytest.approx(n, rel=1e-12)
    assert lambda0(dim, 0.005, re_l0 * 0.005) == pytest.approx(lam / 4, rel=1e-12)


def test_known_neighbour_counts():
    # 2D, re = 2.1 l0: 4 at l0, 4 at sqrt2 l0, 4 at 2 l0 -> 12 neighbours
    from mps.physics.lattice import lattice_offsets

    assert len(lattice_offsets(2, 1.0, 2.1)) == 12
    assert len(lattice_offsets(3, 1.0, 2.1)) == 6 + 12 + 8 + 6  # l0, sqrt2, sqrt3, 2 l0


def test_surface_fmag0_positive_and_points_out():
    for dim in (2, 3):
        f0 = surface_fmag0(dim, 0.01, 0.021)
        assert f0 > 0.1


@pytest.mark.parametrize("dim", [2, 3])
def test_laplacian_scale_is_exact_on_a_quadratic_field(dim):
    """Eq. (5) on the perfect lattice, phi = |r|^2 (lap phi = 2 dim everywhere): lap_scale times the
    weighted sum of phi_j - phi_i over the lattice neighbours within re_lap, brute force here, must
    give 2 dim (not lap_scale's own formula restated)."""
    l0 = 0.01
    lc = LatticeConstants.build(dim, l0, 2.1, 3.1)
    k = 4
    s = 0.0
    for c in itertools.product(range(-k, k + 1), repeat=dim):
        r = l0 * math.sqrt(sum(x * x for x in c))
        if 0 < r < lc.re_lap:
            s += (r * r - 0.0) * (lc.re_lap / (0.85 * r + 0.15 * lc.re_lap) - 1)
    assert lc.lap_scale * s == pytest.approx(2 * dim, rel=1e-12)
