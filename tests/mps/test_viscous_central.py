"""mps.viscous = "central" (issue 11): the pairwise-central viscous form against its analytic values.

<nu lap u>_i = nu visc_scale sum_j ((u_j - u_i).r_ij) r_ij W / r^2 (mps.physics.kernels.central_viscous_coef)
tends to nu (lap u + 2 grad div u).  Checked on the square lattice at re = 3.1 l0, particle i at
the centre of a full neighbourhood, through the predict stage (dt = 1, g = 0: u* - u = <nu lap u>).
"""
import numpy as np
import pytest

from mps import config as C
from mps.backends import bodies as B
from mps.backends import cpu_kernels as K
from mps.physics.kernels import FLUID, weight
from mps.physics.lattice import LatticeConstants, lattice_offsets
from mps.run import resolve_config

L0 = 0.01
NU = 1e-3


def _grid(m=8):
    ax = np.arange(-m, m + 1) * L0
    X, Z = np.meshgrid(ax, ax, indexing="ij")
    pos = np.zeros((X.size, 3))
    pos[:, 0], pos[:, 2] = X.ravel(), Z.ravel()
    return pos


def _lab_consts(lc, **kw):
    """The Consts of a scheme-lab stage on the lattice lc: every switch off (0) unless given in kw; dt = 1 ms, water."""
    z = {k: 0.0 for k in B.Consts._fields}
    z.update(dt=1e-3, rho=1000.0, re_n=lc.re_n, re_lap=lc.re_lap, n0=lc.n0, lap_scale=lc.lap_scale,
             d_over_n0=lc.d_over_n0, dim=2.0, l0=L0, fallback_det=B.CORRECTION_FALLBACK_DET)
    z.update(kw)
    return B.Consts(**z)


def _visc(pos, vel, central):
    """u* - u of the predict stage with dt = 1 and no gravity: nu <lap u> (both forms)."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    z = {k: 0.0 for k in B.Consts._fields}
    z.update(dt=1.0, nu=NU, re_n=lc.re_n, re_lap=lc.re_lap, n0=lc.n0, lap_scale=lc.lap_scale,
             d_over_n0=lc.d_over_n0, dim=2.0, l0=L0, fallback_det=B.CORRECTION_FALLBACK_DET,
             visc_scale=lc.central_scale, viscous_central=int(central))
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    out, fvisc = np.empty_like(pos), np.empty_like(pos)
    K.predict(pos, vel, np.full(len(pos), FLUID, np.int8), ptr, idx, B.Consts(**z), 0.0, 0.0, 0.0, out, fvisc)
    return out - vel


def _centre(pos):
    return int(np.argmin(np.sum(pos * pos, axis=1)))


def test_central_form_is_exact_for_a_simple_shear_and_laplacian_form_agrees():
    pos = _grid()
    vel = np.zeros_like(pos)
    vel[:, 0] = (pos[:, 2] / L0) ** 2 * 0.1  # u = 0.1 (z / l0)^2: nu lap u = (0.2 nu / l0^2, 0)
    i = _centre(pos)
    for central in (True, False):
        a = _visc(pos, vel, central)[i]
        assert a[0] == pytest.approx(0.2 * NU / L0 ** 2, rel=1e-12)
        assert abs(a[2]) < 1e-12 * abs(a[0])


def test_central_form_gives_nothing_for_a_rigid_rotation_and_a_uniform_stream():
    """The pair term is along r_ij and vanishes for (u_j - u_i) perpendicular to r_ij, so a block of
    liquid in rigid rotation plus a uniform stream feels no viscous force anywhere, its truncated
    edges included (a rigid motion has no stress).  Eq. (5) on u cancels for this linear field only
    inside a full neighbourhood: at the edges it brakes the rotation."""
    pos = _grid(6)
    om = 2.0
    vel = np.zeros_like(pos)
    vel[:, 0], vel[:, 2] = -om * pos[:, 2], om * pos[:, 0]
    vel[:, 0] += 0.3
    a = _visc(pos, vel, True)
    assert np.max(np.abs(a)) < 1e-13  # every particle, edges included (measured ~1e-17)
    b = _visc(pos, vel, False)
    assert np.max(np.abs(b)) > 1e-3  # the Laplacian form brakes a rotating block at its edges


def test_central_form_on_a_divergence_free_quadratic_field_carries_the_lattice_anisotropy():
    """u = c (x^2, -2 x z) (div u = 0, lap u = (2c, 0)): the central sum gives visc_scale c (S4 - 2 S22)
    with S4 = sum W x^4 / r^2; an isotropic kernel would have S4 = 3 S22 and give 2c exactly.
    On the square lattice at 3.1 l0, S4 / (3 S22) = 1.016, so the value is 4.9 % high: checked
    against the lattice moments (the implementation) and against 2c within that anisotropy."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    off = lattice_offsets(2, L0, lc.re_lap)
    r2 = np.sum(off * off, axis=1)
    w = np.array([weight(x, lc.re_lap) for x in np.sqrt(r2)])
    s4 = float(np.sum(w * off[:, 0] ** 4 / r2))
    s22 = float(np.sum(w * off[:, 0] ** 2 * off[:, 1] ** 2 / r2))
    assert s22 == pytest.approx(lc.shear22, rel=1e-12)
    aniso = s4 / (3 * s22)
    assert 1.0 < aniso < 1.02
    pos = _grid()
    c = 0.1 / L0 ** 2
    vel = np.zeros_like(pos)
    vel[:, 0], vel[:, 2] = c * pos[:, 0] ** 2, -2 * c * pos[:, 0] * pos[:, 2]
    a = _visc(pos, vel, True)[_centre(pos)]
    assert a[0] == pytest.approx(NU * lc.central_scale * c * (s4 - 2 * s22), rel=1e-12)
    assert a[0] == pytest.approx(2 * NU * c, rel=3 * (aniso - 1) + 1e-9)


def test_central_scale_is_close_to_d_plus_2_laplacian_scales():
    """Isotropic kernel: visc_scale = (D + 2) lap_scale.  The lattice sums at 3.1 l0: 4.05 (2D), 5.00 (3D)."""
    for dim, want in ((2, 4.0), (3, 5.0)):
        lc = LatticeConstants.build(dim, L0, 2.1, 3.1)
        assert lc.central_scale / lc.lap_scale == pytest.approx(want, rel=0.015)


def test_central_form_dissipates_the_strain_energy_only():
    """The rate of kinetic-energy change of the viscous stage, sum_i u_i . <nu lap u>_i, is
    -nu visc_scale / 2 sum_(i,j) ((u_j - u_i).r_ij)^2 W / r^2 <= 0 (pairs counted twice), for any field."""
    pos = _grid(5)
    rng = np.random.default_rng(3)
    vel = rng.normal(size=pos.shape)
    vel[:, 1] = 0.0
    a = _visc(pos, vel, True)
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    d = pos[None, :, :] - pos[:, None, :]
    r2 = np.sum(d * d, axis=2)
    du = vel[None, :, :] - vel[:, None, :]
    r = np.sqrt(r2)
    w = np.where((r > 0) & (r < lc.re_lap), lc.re_lap / (0.85 * r + 0.15 * lc.re_lap) - 1.0, 0.0)
    q = np.where(r2 > 0, np.sum(du * d, axis=2) ** 2 / np.where(r2 > 0, r2, 1.0), 0.0)
    want = -0.5 * NU * lc.central_scale * float(np.sum(q * w))
    assert float(np.sum(vel * a)) == pytest.approx(want, rel=1e-10)
    assert want < 0


def test_viscous_option_is_checked_by_name():
    assert resolve_config("standing_wave", [{"mps": {"viscous": "central"}}]).mps.viscous == "central"
    assert resolve_config("standing_wave", []).mps.viscous == "laplacian"
    with pytest.raises(C.ConfigError, match="mps.viscous"):
        resolve_config("standing_wave", [{"mps": {"viscous": "monaghan"}}])


def test_surface_offset_gives_surface_particles_the_pressure_at_their_depth():
    """mps.surface_offset (issue 11, tried in session 6, not adopted): a surface particle whose centre
    lies d = offset l0 below the free surface gets P_s = d (-dP/dn).  On a block of lattice with a
    hydrostatic P = rho g (z_top - z) + P0 the top row's value is rho g d, whatever P0 (the slope is
    a least-squares fit with an intercept); other particles get 0, and offset 0 gives 0 everywhere."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    pos = _grid(6)
    top = pos[:, 2] > 5.5 * L0
    surf = top.astype(np.int8)
    rho_g = 1000 * 9.81
    p = rho_g * (6 * L0 - pos[:, 2]) + 123.0
    ptr, idx = K.neighbour_list(pos, lc.re_n)
    for off, want in ((0.5, 0.5 * L0 * rho_g), (0.0, 0.0)):
        z = {k: 0.0 for k in B.Consts._fields}
        z.update(re_n=lc.re_n, re_lap=lc.re_lap, n0=lc.n0, d_over_n0=lc.d_over_n0, dim=2.0, l0=L0,
                 surface_offset=off * L0)
        ps = np.full(len(pos), -1.0)
        K.surface_values(pos, p, np.full(len(pos), FLUID, np.int8), surf, ptr, idx, B.Consts(**z), ps)
        inner_top = top & (np.abs(pos[:, 0]) < 3.5 * L0)  # a full half-neighbourhood below
        assert np.allclose(ps[inner_top], want, rtol=1e-9, atol=1e-9)
        assert np.all(ps[~top] == 0.0)
    with pytest.raises(C.ConfigError, match="mps.surface_offset"):
        resolve_config("standing_wave", [{"mps": {"surface_offset": 1.5}}])


def test_ppe_void_dirichlet_fills_the_missing_neighbours_of_rows_under_the_surface():
    """mps.ppe_void = "dirichlet" (issue 11, session 6): a row with a free-surface neighbour gets the
    kernel weight of its missing (void) neighbours on the diagonal, so its diagonal is the full
    lattice's 2D/lambda; rows deep inside (full neighbourhood) and the default are unchanged."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    pos = _grid(8)
    top = pos[:, 2] > 7.5 * L0
    surf = top.astype(np.int8)
    ptype = np.full(len(pos), FLUID, np.int8)
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    full = lc.lap_scale * lc.n0_lap
    diags = {}
    for void in (0, 1):
        c = _lab_consts(lc, lap_full=full, void_dirichlet=void)
        diag, vals, rhs = np.empty(len(pos)), np.empty(len(idx)), np.empty(len(pos))
        K.assemble_ppe(pos, np.zeros_like(pos), ptype, surf, np.full(len(pos), lc.n0), ptr, idx, c,
                       np.zeros(len(pos)), np.zeros(len(pos)), diag, vals, rhs)
        diags[void] = diag
    second = (np.abs(pos[:, 2] - 7 * L0) < 1e-9) & (np.abs(pos[:, 0]) < 4.5 * L0)  # one row under the surface
    deep = (np.abs(pos[:, 2]) < 1e-9) & (np.abs(pos[:, 0]) < 4.5 * L0)
    assert np.all(diags[0][second] < 0.95 * full)  # eq. (5): the void's share is missing (0.908 of it measured)
    assert np.allclose(diags[1][second], full, rtol=1e-12)
    assert np.allclose(diags[0][deep], full, rtol=1e-12) and np.array_equal(diags[0][deep], diags[1][deep])
    with pytest.raises(C.ConfigError, match="mps.ppe_void"):
        resolve_config("standing_wave", [{"mps": {"ppe_void": "robin"}}])


def test_ppe_moment_makes_rows_under_the_surface_exact_for_a_linear_pressure():
    """mps.ppe_moment (issue 11, session 15): eq. (5) on a truncated neighbourhood reads a linear P as
    -sum_j a_ij r_ij . grad P (its first moment); with grad P taken from the last step's P (the corrected
    gradient) that term moves to b.  For P = P0 - rho g z on a block under a flat surface (surface
    particles Dirichlet with their own linear value, so the block's P is exactly linear), the
    residual A P - b of every unknown row is zero with the option and of the size of rho g l0 without."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    pos = _grid(8)
    top = pos[:, 2] > 7.5 * L0
    surf = top.astype(np.int8)
    ptype = np.full(len(pos), FLUID, np.int8)
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    p = 2000.0 - 1000.0 * 9.81 * pos[:, 2] + 300.0 * pos[:, 0]  # a linear field with a horizontal part too
    res = {}
    for moment in (0, 1):
        c = _lab_consts(lc, lap_moment=moment)
        diag, vals, rhs = np.empty(len(pos)), np.empty(len(idx)), np.empty(len(pos))
        ps = np.where(top, p, 0.0)  # the surface particles' Dirichlet values: the linear field itself
        K.assemble_ppe(pos, np.zeros_like(pos), ptype, surf, np.full(len(pos), lc.n0), ptr, idx, c,
                       ps, p, diag, vals, rhs)
        ap = diag * p
        for i in range(len(pos)):
            for k in range(ptr[i], ptr[i + 1]):
                ap[i] += vals[k] * p[idx[k]]
        res[moment] = ap - rhs
    inner = ~top & (np.abs(pos[:, 0]) < 4.5 * L0) & (pos[:, 2] > -4.5 * L0)  # unknown rows away from the block's sides
    under = inner & (pos[:, 2] > 5.5 * L0)  # the two rows under the surface row whose 3.1 l0 reaches the void
    deep = inner & (np.abs(pos[:, 2]) < 1e-9)
    scale = lc.lap_scale * lc.n0_lap * 1000.0 * 9.81 * L0  # a row's full diagonal times rho g l0
    assert np.max(np.abs(res[1][inner])) < 1e-9 * scale
    assert np.min(np.abs(res[0][under])) > 1e-3 * scale  # without it: 0.006 and 0.19 of it two rows and one row under the surface
    assert np.max(np.abs(res[0][deep])) < 1e-9 * scale  # a full, symmetric row is exact either way
    cfg = resolve_config("standing_wave", [{"mps": {"ppe_moment": "all"}}])
    assert cfg.mps.ppe_moment == "all"
    with pytest.raises(C.ConfigError, match="mps.ppe_moment"):
        resolve_config("standing_wave", [{"mps": {"ppe_moment": "linear"}}])


def _correct_dv(pos, p, gate, kappa=1.0):
    """u^{n+1} - u* of the corrected_stab correction (dt = 1e-3, rho = 1000) at every particle."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    c = _lab_consts(lc, gradient=B.GRADIENTS["corrected_stab"], stab_coef=kappa, stab_normal=1.0, stab_gate=gate)
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    vel = np.zeros_like(pos)
    K.pressure_correct_difference(pos, vel, p, np.full(len(pos), FLUID, np.int8), np.zeros(len(pos), np.int8),
                                  ptr, idx, c, np.empty_like(pos), np.empty_like(pos))
    return vel, lc


def test_stab_gate_keeps_the_restoring_term_only_where_a_particle_is_crowded():
    """mps.stab_gate (issue 11, session 15): corrected_stab's restoring term 2 kappa (P_i - Phat_i) S_i
    scaled by clip((n_i/n0 - 1)/gate, 0, 1).  A particle pushed 0.2 l0 towards a neighbour (n_i > n0)
    keeps the whole term; one whose neighbour on one side was taken away (n_i < n0) loses it, and moves
    as with kappa = 0; the gate off (0) is the term as is."""
    pos = _grid(6)
    p = 5000.0 - 1000.0 * 9.81 * pos[:, 2]
    centre = int(np.argmin(np.abs(pos[:, 0]) + np.abs(pos[:, 2])))
    crowded = pos.copy()
    crowded[centre, 0] += 0.2 * L0  # n_i = 1.024 n0
    v_on, lc = _correct_dv(crowded, p, 0.0)
    v_gate, _ = _correct_dv(crowded, p, 0.01)
    v_off, _ = _correct_dv(crowded, p, 0.0, kappa=0.0)
    assert abs(v_on[centre, 0] - v_off[centre, 0]) > 1e-6  # the term acts here ...
    assert v_gate[centre, 0] == pytest.approx(v_on[centre, 0], rel=1e-12)  # ... and the gate keeps it (n_i > 1.01 n0)
    right = int(np.argmin(np.abs(pos[:, 0] - L0) + np.abs(pos[:, 2])))
    sparse = np.delete(pos, right, axis=0)  # the right neighbour gone: n_i < n0, S_i points left
    ps = np.delete(p, right)
    c2 = int(np.argmin(np.abs(sparse[:, 0]) + np.abs(sparse[:, 2])))
    v_on, _ = _correct_dv(sparse, ps, 0.0)
    v_gate, _ = _correct_dv(sparse, ps, 0.01)
    v_off, _ = _correct_dv(sparse, ps, 0.0, kappa=0.0)
    assert abs(v_on[c2, 0] - v_off[c2, 0]) > 1e-6
    assert v_gate[c2, 0] == pytest.approx(v_off[c2, 0], rel=1e-12, abs=1e-15)
    with pytest.raises(C.ConfigError, match="mps.stab_gate"):
        resolve_config("standing_wave", [{"mps": {"stab_gate": 2.0}}])


def _shift_vel(pos, vel, surf, eps):
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    c = _lab_consts(lc, shift=B.SHIFTS["ops"], shift_coef=0.0, vel_filter=eps)
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    pos_out, vel_out = np.empty_like(pos), np.empty_like(pos)
    K.shift(pos, vel, np.full(len(pos), FLUID, np.int8), surf, ptr, idx, c, pos_out, vel_out)
    return vel_out


def test_vel_filter_leaves_a_potential_flow_alone_and_damps_particle_scale_noise():
    """mps.vel_filter (issue 11, session 15): u_i += eps (<u_j - u_i>_W - G_i <r_ij>_W) for fluid particles whose
    neighbours are all interior fluid.  Zero for the harmonic quadratic field u = (x^2 - z^2, -2 x z) (a potential
    flow) on the lattice, so it does not damp a smooth wave there; a checkerboard's particle-scale velocity is
    relaxed towards its neighbours'; particles with a surface neighbour are left alone."""
    pos = _grid(8)
    x, zz = pos[:, 0], pos[:, 2]
    surf = (zz > 7.5 * L0).astype(np.int8)
    smooth = np.zeros_like(pos)
    smooth[:, 0] = (x * x - zz * zz) / L0 * 0.1
    smooth[:, 2] = -2.0 * x * zz / L0 * 0.1
    out = _shift_vel(pos, smooth, surf, 0.1)
    inner = (np.abs(x) < 5.5 * L0) & (np.abs(zz) < 5.5 * L0)
    assert np.max(np.abs(out[inner] - smooth[inner])) < 1e-12
    sign = (-1.0) ** (np.rint(x / L0) + np.rint(zz / L0))
    noisy = smooth.copy()
    noisy[:, 0] += 1e-3 * sign
    out = _shift_vel(pos, noisy, surf, 0.1)
    assert np.all(np.abs(out[inner, 0] - smooth[inner, 0]) < 0.999e-3)  # the checkerboard is relaxed ...
    assert np.all(np.abs(out[inner, 0] - smooth[inner, 0]) > 0.5e-3)  # ... by a fraction of eps per step
    near = (zz > 5.5 * L0) & (np.abs(x) < 5.5 * L0)  # within re_n (2.1 l0) of the surface row
    assert np.array_equal(out[near], noisy[near])
    with pytest.raises(C.ConfigError, match="mps.vel_filter"):
        resolve_config("standing_wave", [{"mps": {"vel_filter": 0.02}}])  # the default scheme has no shift stage


def _source_rhs(pos, vel, surf, corrected, ptype=None):
    """b of the PPE rows (gamma = 0, n = n0, no Dirichlet values): -(rho/dt) div u* of each unknown row."""
    lc = LatticeConstants.build(2, L0, 2.1, 3.1)
    ptype = np.full(len(pos), FLUID, np.int8) if ptype is None else ptype
    ptr, idx = K.neighbour_list(pos, lc.re_lap)
    c = _lab_consts(lc, div_corrected=int(corrected))
    diag, vals, rhs = np.empty(len(pos)), np.empty(len(idx)), np.empty(len(pos))
    K.assemble_ppe(pos, vel, ptype, surf, np.full(len(pos), lc.n0), ptr, idx, c,
                   np.zeros(len(pos)), np.zeros(len(pos)), diag, vals, rhs)
    return rhs


def test_corrected_divergence_is_exact_for_a_divergence_free_linear_flow_under_a_surface_and_on_a_disordered_packing():
    """mps.divergence = "corrected" (issue 11, session 16): eq. (7)'s D/n0 divergence reads a divergence-free linear
    field u_j - u_i = H r_ij, tr H = 0, as (D/n0) tr(H M_i), which is zero only where the neighbourhood is full and
    centrosymmetric.  Under a flat surface (the rows whose 2.1 l0 reaches the void) and on a jittered packing the
    standard form gives a source; the corrected one gives none there, and the two agree on the full lattice."""
    rho_dt = 1000.0 / 1e-3
    a, b, w = 0.8, 0.3, 0.5  # 1/s: a strain (a, b) and a rotation (w)

    def flow(pos):
        x, z = pos[:, 0], pos[:, 2]
        vel = np.zeros_like(pos)
        vel[:, 0] = a * x + (b + w) * z
        vel[:, 2] = (b - w) * x - a * z
        return vel

    pos = _grid(8)
    top = pos[:, 2] > 7.5 * L0
    surf = top.astype(np.int8)
    inner = ~top & (np.abs(pos[:, 0]) < 4.5 * L0) & (pos[:, 2] > -4.5 * L0)
    under = inner & (pos[:, 2] > 6.5 * L0)  # the row under the surface row
    deep = inner & (np.abs(pos[:, 2]) < 1e-9)
    std, cor = (_source_rhs(pos, flow(pos), surf, k) for k in (0, 1))
    scale = rho_dt * a  # the source of a divergence of the strain's size
    assert np.min(np.abs(std[under])) > 1e-3 * scale  # the standard form: a source under the surface
    assert np.max(np.abs(cor[inner])) < 1e-9 * scale
    assert np.allclose(std[deep], cor[deep], rtol=0, atol=1e-9 * scale)
    rng = np.random.default_rng(3)
    jit = pos.copy()
    jit[:, [0, 2]] += rng.uniform(-0.15, 0.15, (len(pos), 2)) * L0
    interior = (np.abs(jit[:, 0]) < 4.5 * L0) & (np.abs(jit[:, 2]) < 4.5 * L0)
    nosurf = np.zeros(len(pos), np.int8)
    std, cor = (_source_rhs(jit, flow(jit), nosurf, k) for k in (0, 1))
    assert np.median(np.abs(std[interior])) > 1e-2 * scale
    assert np.max(np.abs(cor[interior])) < 1e-9 * scale
    cfg = resolve_config("standing_wave", [{"mps": {"divergence": "corrected"}}])
    assert cfg.mps.divergence == "corrected"
    with pytest.raises(C.ConfigError, match="mps.divergence"):
        resolve_config("standing_wave", [{"mps": {"divergence": "gauss"}}])


def test_corrected_off_contact_keeps_the_standard_divergence_at_the_contact_line_only():
    """mps.divergence = "corrected_off_contact" (issue 11, session 21): the corrected divergence everywhere but in the
    rows with both a wall neighbour (within re_n) and a free-surface fluid neighbour (within re_lap), where the
    standard form of eq. (7) is kept; the corrective matrix of that one-sided, truncated neighbourhood amplified the
    divergence into bursts.  A block under a flat surface against a wall column on its left, in a divergence-free
    linear flow (the wall particles moving with it): no source anywhere with "corrected"; with the new form the
    standard form's source in the contact-line corner and none elsewhere."""
    from mps.physics.kernels import WALL
    rho_dt = 1000.0 / 1e-3
    a, b = 0.8, 0.3
    pos = _grid(8)
    x, z = pos[:, 0], pos[:, 2]
    vel = np.zeros_like(pos)
    vel[:, 0] = a * x + b * z
    vel[:, 2] = b * x - a * z
    ptype = np.where(x < -6.5 * L0, WALL, FLUID).astype(np.int8)
    surf = ((z > 7.5 * L0) & (ptype == FLUID)).astype(np.int8)
    std, cor, off = (_source_rhs(pos, vel, surf, k, ptype) for k in (0, 1, 2))
    scale = rho_dt * a
    fluid_rows = (ptype == FLUID) & (surf == 0) & (np.abs(x) < 7.5 * L0) & (z > -6.5 * L0)
    corner = fluid_rows & (x < -6.5 * L0 + 2.05 * L0) & (z > 7.5 * L0 - 3.05 * L0)  # a wall within 2.1, the surface within 3.1 l0
    assert corner.sum() >= 4 and (fluid_rows & ~corner).sum() > 100
    assert np.max(np.abs(cor[fluid_rows])) < 1e-9 * scale
    assert np.max(np.abs(off[fluid_rows & ~corner])) < 1e-9 * scale  # corrected away from the contact line ...
    assert np.array_equal(off[corner], std[corner])  # ... standard in it, where it is not zero under the surface:
    assert np.min(np.abs(std[corner & (z > 6.5 * L0)])) > 1e-3 * scale
    assert resolve_config("standing_wave", [{"mps": {"divergence": "corrected_off_contact"}}]).mps.divergence == \
        "corrected_off_contact"
