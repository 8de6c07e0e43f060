"""Cell-linked-list neighbour search against brute force."""
import numpy as np
import pytest
from scipy.spatial.distance import cdist

from mps.backends import cpu_kernels as K


@pytest.mark.parametrize("dim", [2, 3])
def test_cell_list_equals_brute_force(dim):
    rng = np.random.default_rng(42 + dim)
    n = 1500 if dim == 2 else 2500
    pos = np.zeros((n, 3))
    cols = [0, 2] if dim == 2 else [0, 1, 2]
    pos[:, cols] = rng.uniform(-0.2, 0.3, size=(n, dim))
    cutoff = 0.034
    ptr, idx = K.neighbour_list(pos, cutoff)
    d = cdist(pos, pos)
    for i in range(n):
        brute = set(np.flatnonzero((d[i] < cutoff) & (np.arange(n) != i)))
        assert set(idx[ptr[i]:ptr[i + 1]]) == brute
    assert ptr[-1] == int(((d < cutoff).sum() - n))


def test_coincident_and_far_points():
    pos = np.array([[0.0, 0, 0], [0.0, 0, 0], [10.0, 0, 0], [10.0, 0, 0.01]])
    ptr, idx = K.neighbour_list(pos, 0.02)
    assert list(idx[ptr[0]:ptr[1]]) == [1]
    assert list(idx[ptr[2]:ptr[3]]) == [3]


def _two_sweep_reference(pos, cutoff):
    """The count-then-fill list the one-sweep build replaced: the same cells, in the same order."""
    lo, ncell, start, order = K.build_cells(pos, cutoff)
    rows = []
    for i in range(pos.shape[0]):
        c = [min(max(int((pos[i, a] - lo[a]) / cutoff), 0), ncell[a] - 1) for a in range(3)]
        row = []
        for ax in range(max(c[0] - 1, 0), min(c[0] + 2, ncell[0])):
            for ay in range(max(c[1] - 1, 0), min(c[1] + 2, ncell[1])):
                for az in range(max(c[2] - 1, 0), min(c[2] + 2, ncell[2])):
                    cc = (ax * ncell[1] + ay) * ncell[2] + az
                    for j in order[start[cc]:start[cc + 1]]:
                        if j != i and np.sum((pos[j] - pos[i]) ** 2) < cutoff ** 2:
                            row.append(j)
        rows.append(row)
    return rows


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("cap", [0, 3, 1000])
def test_one_sweep_list_has_the_cell_order_whatever_the_room(cap, dim):
    """Issue 12: rows that do not fit the room given repeat the sweep; the list (and each row's order,
    which sets every stage's summation order) is the same for any room.  In 3D the longest row outgrows
    the default room (64), and a full row is followed by more candidates: the branch-free pass must not
    let them overwrite its last pair."""
    rng = np.random.default_rng(7)
    pos = np.zeros((400, 3))
    pos[:, [0, 2] if dim == 2 else [0, 1, 2]] = rng.uniform(0.0, 0.2 if dim == 2 else 0.06, size=(400, dim))
    ptr, idx, sptr, sidx, longest = K.sized_neighbour_list(pos, 0.03, 0.02, cap)
    ref = _two_sweep_reference(pos, 0.03)
    assert [idx[ptr[i]:ptr[i + 1]].tolist() for i in range(400)] == ref
    assert longest == max(len(r) for r in ref) and idx.dtype == np.int32
    short = _filtered(pos, ptr, idx, 0.02)  # the short list of the same sweep = the long one filtered
    assert [sidx[sptr[i]:sptr[i + 1]].tolist() for i in range(400)] == short



def _filtered(pos, ptr, idx, cutoff):
    """Each row of the list (ptr, idx) with its pairs closer than ``cutoff``, in the row's order."""
    return [[j for j in idx[ptr[i]:ptr[i + 1]].tolist() if np.sum((pos[j] - pos[i]) ** 2) < cutoff ** 2]
            for i in range(len(ptr) - 1)]


def test_short_list_keeps_the_pairs_within_its_radius_in_order():
    rng = np.random.default_rng(8)
    pos = np.zeros((300, 3))
    pos[:, :] = rng.uniform(0.0, 0.15, size=(300, 3))
    ptr, idx, sptr, sidx, _ = K.sized_neighbour_list(pos, 0.04, 0.025, 0)
    ptr0, idx0 = K.neighbour_list(pos, 0.04)  # the list alone (no short list built) is the same list
    assert np.array_equal(ptr0, ptr) and np.array_equal(idx0, idx)
    assert [sidx[sptr[i]:sptr[i + 1]].tolist() for i in range(300)] == _filtered(pos, ptr, idx, 0.025)


def test_bounds_equal_numpy_and_see_non_finite_positions():
    """Issue 12: the one-pass bounds used by the list rebuild are numpy's min / max; an axis holding a NaN or an
    infinity stays non-finite, so the rebuild's divergence check still fires."""
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(500, 3))
    lo, hi = K.bounds(pos)
    assert np.array_equal(lo, pos.min(axis=0)) and np.array_equal(hi, pos.max(axis=0))
    for bad in (np.nan, np.inf, -np.inf):
        p = pos.copy()
        p[123, 1] = bad
        lo, hi = K.bounds(p)
        assert not (np.isfinite(lo[1]) and np.isfinite(hi[1]))
        assert np.isfinite(lo[[0, 2]]).all() and np.isfinite(hi[[0, 2]]).all()
