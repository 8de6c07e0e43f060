"""The CPU backend on its own (no CUDA needed), through the Backend methods: the two bugs the CUDA
comparison found (fixed in 0d8cf19) must fail here too, where numba-cuda is not installed.

* The correction (eq. 4) reads every neighbour at its predicted position r*: against a race-free
  evaluation from the same r*, u* and P (tests/cuda/sim_checks._race_free_correct, a Python loop
  over the shared njit formulas) the positions agree to rounding, 4 ulps of the largest coordinate
  (2.8e-16 m; measured 0 m).  Updated in place, as before 0d8cf19 (re-introduced on a scratch edit),
  they differ by 2.6e-6 m after one step at l0 = 30 mm.
* A NaN position makes ensure_neighbours raise (max_displacement once lost the NaN: no rebuild, no
  check, the run went on).
"""
import numpy as np
import pytest

from mps.backends.base import DivergenceError
from mps.backends.cpu import CPUBackend
from mps.run import build_particles, resolve_config
from mps.step import advance, step_params
from tests.cuda.sim_checks import _race_free_correct


def _state():
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}}])
    prm, _ = step_params(cfg)
    host, _ = build_particles(cfg)
    b = CPUBackend("float64")
    return cfg, prm, b, b.create(host, prm)


def test_correction_reads_the_predicted_positions():
    cfg, prm, b, st = _state()
    seen = {}
    real = b.correct

    def correct(s):
        seen.update(pos=s.pos.copy(), vel=s.vel.copy(), p=s.p.copy())
        real(s)

    b.correct = correct
    advance(b, st, cfg, 0.0)
    pos1, vel1 = _race_free_correct(seen["pos"], seen["vel"], seen["p"], st.ptype, st.ptr, st.idx, prm)
    moved = np.max(np.abs(pos1 - seen["pos"]))
    assert moved > 1e-5  # the correction does move the particles (1.5e-4 m)
    ulps = 4 * np.finfo(np.float64).eps * np.max(np.abs(seen["pos"]))
    assert np.max(np.abs(st.pos - pos1)) <= ulps, np.max(np.abs(st.pos - pos1))
    # velocities: the same sums in another order (measured 1e-15 of the largest speed)
    assert np.max(np.abs(st.vel - vel1)) <= 1e-13 * np.max(np.abs(vel1))


@pytest.mark.parametrize("which", ["first", "last"])
def test_nan_position_raises_in_ensure_neighbours(which):
    _, _, b, st = _state()
    fl = np.flatnonzero(st.ptype == 0)
    st.pos[fl[0] if which == "first" else fl[-1], 0] = np.nan
    with pytest.raises(DivergenceError, match="non-finite particle positions"):
        b.ensure_neighbours(st)


def test_density_and_surface_pass_against_a_python_evaluation_of_eqs_3_and_8():
    """bodies.density_and_surface_flag (one neighbour pass for n and the surface flags, issue 12) on a disordered
    state with a free surface, splashes and dry walls (1.2 Hz, 0.4 s at 30 mm): n with the bits of the
    number_density stage, |F| to rounding and every flag as a Python loop over the shared formulas gives them
    (eq. 3; eq. 8 for fluid particles, the density test for walls, never a dummy).  Before the fusion the
    two-stage version gave the same bits (commit of the fusion)."""
    import math

    from mps.backends import cpu_kernels as K
    from mps.physics.kernels import DUMMY, WALL, is_surface, surface_term, wall_is_dry, weight

    cfg, prm, b, st = _state()
    t = 0.0
    while t < 0.4 - 1e-9:
        t = advance(b, st, cfg, t).t
    n1 = np.empty_like(st.n)
    K.number_density(st.pos, st.ptr, st.idx, st.c.re_n, n1)
    n2, s2, f2 = np.empty_like(st.n), np.empty_like(st.surf), np.empty_like(st.fmag)
    K.density_and_surface(st.pos, st.ptype, st.ptr, st.idx, st.c, n2, s2, f2)
    assert np.array_equal(n1, n2)
    c = st.c
    for i in range(st.pos.shape[0]):
        f = np.zeros(3)
        for j in st.idx[st.ptr[i]:st.ptr[i + 1]]:
            d = st.pos[i] - st.pos[j]
            r = math.sqrt(float(d @ d))
            if r > 0.0:
                f += surface_term(r, weight(r, c.re_n), c.d_over_n0) * d
        fm = float(np.linalg.norm(f))
        if st.ptype[i] == DUMMY:
            want, fm = 0, 0.0
        elif st.ptype[i] == WALL:
            want = int(wall_is_dry(n1[i], c.n0, c.beta_wall))
        else:
            want = int(is_surface(n1[i], fm, c.n0, c.fmag0, c.alpha, c.beta, c.delta))
        assert s2[i] == want and abs(f2[i] - fm) <= 1e-12 * max(1.0, fm), (i, s2[i], want, f2[i], fm)
    assert 0 < int(s2[st.ptype == 0].sum()) < int((st.ptype == 0).sum()) and s2[st.ptype == 1].any()
