"""Linear sloshing theory (compare.theory): published values, closed forms, limits, convergence."""
import json
import math

import numpy as np
import pytest

from compare import fem
from compare import theory as th
from compare.cli import main as cli_main

R = 0.235
FAST = th.Discretisation(h0_over_size=0.25, levels=2)


@pytest.fixture(scope="module")
def half_full():
    return th.cylinder_theory(R, 0.5, n_modes=5, disc=FAST)


@pytest.fixture(scope="module")
def converged():
    """The product setting (default discretisation), 6 modes."""
    return th.cylinder_theory(R, 0.5, n_modes=6)


def test_half_full_first_eigenvalue_matches_mciver_1989(half_full):
    # McIver 1989 (JFM 201), Faltinsen & Timokha 2009: lambda_1 = omega_1^2 R / g = 1.3557.
    lam1 = half_full.modes.kappa[0] * R
    assert abs(lam1 - 1.3557) < 5e-5
    # Dimensionless: independent of R.
    other = th.cylinder_theory(1.0, 0.5, n_modes=2, disc=FAST)
    assert other.modes.kappa[0] * 1.0 == pytest.approx(lam1, rel=1e-8)


def test_half_full_paper_tank_first_natural_frequency_near_1p2_hz(half_full):
    # SPEC 2: 1.2 Hz is about the first natural frequency of the paper's tank.
    assert half_full.modes.frequency_hz[0] == pytest.approx(1.19731, abs=1e-5)


def test_convergence_is_fourth_order_and_better_than_four_digits(half_full):
    for n in range(1, 5):
        lam = half_full.convergence[f"lambda_{n}"]
        mass = half_full.convergence[f"mass_fraction_{n}"]
        assert lam.monotone and 3.5 < lam.order < 4.5, (n, lam)
        assert mass.monotone and 3.5 < mass.order < 4.5, (n, mass)
        assert lam.significant_digits > 4 and mass.significant_digits > 4
    # Each refinement reduces the change (nested meshes, asymptotic range).
    vals = [lv.kappa[3] for lv in half_full.levels]
    assert abs(vals[2] - vals[1]) < abs(vals[1] - vals[0]) / 8


@pytest.mark.parametrize("fill", [0.15, 0.8])
def test_other_fills_converge_to_four_digits(fill):
    t = th.cylinder_theory(R, fill, n_modes=4, disc=th.Discretisation(levels=3))
    for n in range(1, 5):
        assert t.convergence[f"lambda_{n}"].significant_digits > 4, (fill, n)
        assert t.convergence[f"mass_fraction_{n}"].significant_digits > 4, (fill, n)
    m = t.modes
    assert np.all(np.diff(m.kappa) > 0)
    assert m.mass_fraction.sum() + m.impulsive_mass / m.liquid_mass == pytest.approx(1.0, abs=5e-3)


def test_first_eigenvalue_trends_with_fill():
    # Shallow: the circle's bottom is nearly flat and lambda_1 -> kappa b -> small; full: grows.
    lam = [th.cylinder_theory(R, f, 1, disc=FAST).modes.kappa[0] * R for f in (0.1, 0.3, 0.5, 0.7)]
    assert np.all(np.diff(lam) > 0)


def test_box_fe_matches_closed_form():
    fe = th.box_fe_theory(1.0, 0.3, n_modes=3, disc=th.Discretisation(levels=3))
    cf = th.box_modes(1.0, 0.3, n_modes=3)
    np.testing.assert_allclose(fe.modes.kappa, cf.kappa, rtol=2e-6)
    np.testing.assert_allclose(fe.modes.modal_mass, cf.modal_mass, rtol=2e-5)
    assert fe.modes.impulsive_mass == pytest.approx(cf.impulsive_mass, rel=1e-5)


def test_box_closed_form_modal_mass_from_its_definition():
    # m_n = rho kappa_n (int x phi_n)^2 / int phi_n^2 by quadrature of phi_n = cos(k (x + W/2)).
    w, h = 0.8, 0.25
    cf = th.box_modes(w, h, n_modes=3)
    x = np.linspace(-w / 2, w / 2, 200001)
    for i, n in enumerate((1, 3, 5)):
        k = n * math.pi / w
        phi = np.cos(k * (x + w / 2))
        assert cf.kappa[i] == pytest.approx(k * math.tanh(k * h), rel=1e-12)
        m = 1000.0 * cf.kappa[i] * np.trapezoid(x * phi, x) ** 2 / np.trapezoid(phi ** 2, x)
        assert cf.modal_mass[i] == pytest.approx(m, rel=1e-7)
    # Shallow water: all the liquid sloshes, sum m_n -> m_L (sum 8/(n pi)^2 over odd n = 1),
    # the frozen-surface mass vanishing like h / W.
    r = [th.box_modes(1.0, h, 1).impulsive_mass / th.box_modes(1.0, h, 1).liquid_mass
         for h in (1e-2, 1e-3)]
    assert r[1] < 2e-3 and r[0] / r[1] == pytest.approx(10.0, rel=0.05)


def test_modal_sum_rule_on_one_mesh():
    # Completeness: the frozen-surface mass (computed from its own harmonic problem) plus the
    # masses of *all* discrete modes is the discrete liquid mass.
    mesh = fem.circle_segment_meshes(R, 0.5, R / 3, 0)[0]
    n_surface = len(np.setdiff1d(np.unique(mesh.surface), np.unique(mesh.symmetry)))
    m = th.fe_modes(mesh, n_surface - 2)
    full = th.fe_modes(mesh, 1)
    assert m.impulsive_mass + m.modal_mass.sum() <= m.liquid_mass * (1 + 1e-12)
    assert m.impulsive_mass == pytest.approx(full.impulsive_mass, rel=1e-12)
    # All but the last two discrete modes: the rest carry a tiny mass.
    assert (m.impulsive_mass + m.modal_mass.sum()) / m.liquid_mass == pytest.approx(1.0, abs=2e-4)


def test_mesh_area_is_the_segment_area():
    for fill in (0.2, 0.5, 0.8):
        mesh = fem.circle_segment_meshes(R, fill, R / 4, 1)[-1]
        assert 2 * fem.area(mesh) == pytest.approx(th.segment_area(R, fill), rel=1e-7)
    assert th.segment_area(R, 0.5) == pytest.approx(math.pi * R * R / 2, rel=1e-14)


def test_force_amplitude_limits(half_full):
    m = half_full.modes
    amp, length = 0.015, 0.94
    lo = 1e-3
    rigid = length * m.liquid_mass * (2 * math.pi * lo) ** 2 * amp
    assert th.force_amplitude(m, lo, amp, length)[0] == pytest.approx(rigid, rel=1e-5)
    hi = 1e3
    frozen = length * (m.liquid_mass - m.modal_mass.sum()) * (2 * math.pi * hi) ** 2 * amp
    assert th.force_amplitude(m, hi, amp, length)[0] == pytest.approx(frozen, rel=1e-4)
    # The non-sloshing mass of the truncated sum approaches the frozen-surface mass from above.
    assert m.liquid_mass - m.modal_mass.sum() > m.impulsive_mass
    assert (m.liquid_mass - m.modal_mass.sum()) / m.impulsive_mass - 1 < 5e-3
    # Exact resonance: unbounded undamped, finite with damping; phase flips by pi across f_1.
    f1 = m.frequency_hz[0]
    assert math.isinf(th.force_amplitude(m, f1, amp)[0])
    assert math.isfinite(th.force_amplitude(m, f1, amp, zeta=0.01)[0])
    ph = th.force_phase(m, [f1 * 0.99, f1 * 1.01])
    assert ph[0] == pytest.approx(0.0, abs=1e-12) and abs(ph[1]) == pytest.approx(math.pi)


def test_paper_case_force_amplitudes(half_full):
    m = half_full.modes
    f = np.array([1.0, 1.1, 1.3, 1.4])
    amp = th.force_amplitude(m, f, 0.015, 0.94)
    # m_L = rho pi R^2 / 2 L = 81.54 kg; numbers from the converged theory (see data/README.md).
    assert m.liquid_mass * 0.94 == pytest.approx(1000 * math.pi * R * R / 2 * 0.94, rel=1e-12)
    np.testing.assert_allclose(amp, [111.93, 238.82, 223.60, 104.63], rtol=2e-4)


def test_impulsive_start_history_closed_form_equals_ode(half_full):
    m = half_full.modes
    t = np.linspace(0.0, 4.0, 801)
    closed, j0 = th.force_history(m, t, 0.015, 1.0, 0.94)
    ode, j1 = th.force_history(m, t, 0.015, 1.0, 0.94, zeta=1e-14)
    scale = np.abs(closed).max()
    assert np.abs(closed - ode).max() < 1e-6 * scale
    assert j0 == pytest.approx(j1)
    # The impulse of the jump is the non-sloshing mass times the velocity jump A w.
    assert j0 == pytest.approx(-0.94 * (m.liquid_mass - m.modal_mass.sum()) * 0.015 * 2 * math.pi)
    # Just after the jump the force is continuous from zero (the modal masses are at rest).
    assert abs(closed[1]) < 0.05 * scale


def test_ramped_damped_history_tends_to_the_damped_steady_amplitude(half_full):
    m = half_full.modes
    f, zeta = 1.1, 0.05
    t = np.linspace(0.0, 30.0, 6001)
    hist, j = th.force_history(m, t, 0.015, f, 1.0, ramp_time=2.0, zeta=zeta)
    assert j == 0.0
    late = hist[t > 25.0]
    assert np.abs(late).max() == pytest.approx(th.force_amplitude(m, f, 0.015, 1.0, zeta)[0], rel=2e-3)


XTOL, VTOL, ATOL = 1.5e-17, 1e-16, 8e-16     # 4 ulps of A, A w, A w^2 (A = 15 mm, f = 1.2 Hz)
FD_VTOL, FD_ATOL = 3e-10, 3e-9


def _sway_closed_form(t, A, f, ramp):
    """SPEC 2 written out here, vectorised: x = A r(t) sin(w t), r = (1 - cos(pi t / T_r)) / 2 for
    t < T_r and 1 afterwards, and its derivatives by the product rule."""
    w = 2 * math.pi * f
    if ramp > 0:
        a = math.pi / ramp
        on = t < ramp
        r = np.where(on, 0.5 * (1 - np.cos(a * t)), 1.0)
        dr = np.where(on, 0.5 * a * np.sin(a * t), 0.0)
        ddr = np.where(on, 0.5 * a * a * np.cos(a * t), 0.0)
    else:
        r, dr, ddr = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
    s, c = np.sin(w * t), np.cos(w * t)
    return A * r * s, A * (dr * s + r * w * c), A * (ddr * s + 2 * dr * w * c - r * w * w * s)


def test_tank_motion_against_closed_form_and_finite_differences():
    """compare.theory.tank_motion evaluates mps.physics.motion (one source since 0f52643), so it is
    checked here against SPEC 2's closed form and against central differences of its own x and v."""
    t = np.linspace(0.0, 3.0, 97)
    for ramp in (0.0, 1.3):
        x, v, a = th.tank_motion(t, 0.015, 1.2, ramp)
        xc, vc, ac = _sway_closed_form(t, 0.015, 1.2, ramp)
        # the same arithmetic in another order: measured 0 difference; bound 4 ulps of A, A w, A w^2
        np.testing.assert_allclose(x, xc, rtol=0, atol=XTOL)
        np.testing.assert_allclose(v, vc, rtol=0, atol=VTOL)
        np.testing.assert_allclose(a, ac, rtol=0, atol=ATOL)
    # Central differences of x and v, h = 1e-5 s: truncation h^2/6 A w^3 = 1.1e-10 m/s and
    # h^2/6 A w^4 = 8e-10 m/s^2 (round-off eps A / h ~ 3e-13); measured max 1.2e-10 m/s, 1.0e-9 m/s^2.
    # (At t = T_r the acceleration of this ramp jumps by -A (pi/T_r)^2 / 2 sin(w T_r): avoid it.)
    t = np.linspace(0.1, 2.9, 50)
    t = t[np.abs(t - 1.3) > 1e-3]
    h = 1e-5
    x0, v0, a0 = th.tank_motion(t, 0.015, 1.2, 1.3)
    xp, vp, _ = th.tank_motion(t + h, 0.015, 1.2, 1.3)
    xm, vm, _ = th.tank_motion(t - h, 0.015, 1.2, 1.3)
    np.testing.assert_allclose(v0, (xp - xm) / (2 * h), rtol=0, atol=FD_VTOL)
    np.testing.assert_allclose(a0, (vp - vm) / (2 * h), rtol=0, atol=FD_ATOL)
    # the ramp starts from rest: x, v and a vanish at t = 0, and r = 1/2 at T_r / 2
    x, v, a = th.tank_motion(np.array([0.0, 0.65]), 0.015, 1.2, 1.3)
    assert x[0] == v[0] == a[0] == 0.0
    assert x[1] == pytest.approx(0.5 * 0.015 * math.sin(2 * math.pi * 1.2 * 0.65), rel=1e-14)


def test_cli_json(capsys):
    rc = cli_main(["theory", "--radius", "0.235", "--length", "0.94", "--fill", "0.5",
                   "--amplitude", "0.015", "--freq", "1.0", "1.1", "1.3", "--json", "--levels", "2"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["liquid_mass_kg"] == pytest.approx(81.5424, rel=1e-5)
    assert len(out["natural_frequencies_hz"]) >= 4
    assert out["lambda"][0] == pytest.approx(1.35573, abs=1e-5)
    assert out["modal_mass_fraction"][0] == pytest.approx(0.569156, abs=1e-6)
    assert set(out["force_amplitude_n"]) == {"1.0", "1.1", "1.3"}
    assert out["force_amplitude_n"]["1.0"] == pytest.approx(111.93, rel=1e-4)
    assert out["min_significant_digits_reported_modes"] > 4


def test_cli_says_resonance_and_rejects_bad_input(capsys):
    f1 = th.cylinder_theory(R, 0.5, 1, disc=FAST).modes.frequency_hz[0]
    rc = cli_main(["theory", "--freq", repr(float(f1)), "--json", "--levels", "2", "--modes", "4"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    (v,) = out["force_amplitude_n"].values()
    assert isinstance(v, str) and v.startswith("resonance")
    assert cli_main(["theory", "--fill", "1.2"]) == 2
    assert "fill" in capsys.readouterr().err


def test_theory_matches_its_golden_file(converged):
    """Regression: data/linear_theory_paper_case.json (regenerate with the command in data/README.md)."""
    from compare.config import data_dir

    gold = json.loads((data_dir() / "linear_theory_paper_case.json").read_text())
    t = converged
    assert len(gold["lambda"]) == len(t.modes.kappa)
    np.testing.assert_allclose(t.modes.kappa * R, gold["lambda"], rtol=1e-9)
    np.testing.assert_allclose(t.modes.mass_fraction, gold["modal_mass_fraction"], rtol=1e-8)
    amp = th.force_amplitude(t.modes, [1.0, 1.1, 1.3, 1.4], 0.015, 0.94)
    np.testing.assert_allclose(amp, [gold["force_amplitude_n"][k] for k in ("1.0", "1.1", "1.3", "1.4")],
                               rtol=1e-8)


def _harmonic_polynomial_ritz(n_basis: int):
    """Independent method for the half-full circle (R = 1): Ritz with the harmonic polynomials
    odd in x, Re w^k (k odd) and Im w^k (k even), w = (x + i z) / R; quadrature in polar
    coordinates (exact for these polynomials).  Returns (lambda_n, m_n / m_L) of the first 4."""
    import scipy.linalg as sla

    ks = np.arange(1, n_basis + 1)
    xr, wr = np.polynomial.legendre.leggauss(n_basis + 4)
    r, wr = (xr + 1) / 2, wr / 2
    xt, wt = np.polynomial.legendre.leggauss(2 * n_basis + 8)
    theta, wt = (xt - 1) / 2 * math.pi, wt * math.pi / 2
    rr, tt = np.meshgrid(r, theta, indexing="ij")
    weight = np.outer(wr, wt) * rr
    w = rr * np.exp(1j * tt)
    gx, gz = [], []
    for k in ks:
        d = k * w ** (k - 1)
        gx.append(d.real if k % 2 else d.imag)
        gz.append(-d.imag if k % 2 else d.real)
    gx, gz = np.array(gx), np.array(gz)
    K = np.einsum("iab,jab,ab->ij", gx, gx, weight) + np.einsum("iab,jab,ab->ij", gz, gz, weight)
    xs, ws = np.polynomial.legendre.leggauss(n_basis + 4)
    us = np.array([xs ** k if k % 2 else 0 * xs for k in ks])   # Im w^k vanishes on z = 0
    s = ks % 2 == 1
    n = ~s
    schur = K[np.ix_(s, s)] - K[np.ix_(s, n)] @ np.linalg.solve(K[np.ix_(n, n)], K[np.ix_(n, s)])
    m_s = (us[s] * ws) @ us[s].T
    kappa, vec = sla.eigh(schur, m_s)
    phi = vec.T @ us[s]                                     # surface values of the modes
    i_x = phi @ (ws * xs)
    i_2 = (phi ** 2) @ ws
    frac = kappa * i_x ** 2 / i_2 / (math.pi / 2)           # m_n / m_L, rho = 1, R = 1
    return kappa[:4], frac[:4]


def test_half_full_agrees_with_an_independent_harmonic_polynomial_ritz_method(converged):
    # FE (curved P2, Richardson) against a spectral Ritz method.  The Ritz values converge (lambda
    # from above) to 6-7 digits by 20-22 functions; the monomial basis is ill-conditioned beyond
    # ~24, so the FE value must lie within the Ritz method's own last change (x2) of its best value.
    lam20, frac20 = _harmonic_polynomial_ritz(20)
    lam22, frac22 = _harmonic_polynomial_ritz(22)
    full = converged
    for fe, a, b in ((full.modes.kappa[:3] * R, lam20[:3], lam22[:3]),
                     (full.modes.mass_fraction[:3], frac20[:3], frac22[:3])):
        band = 2 * np.abs(b - a) + 1e-7 * np.abs(b)
        assert np.all(np.abs(fe - b) <= band), (fe, a, b)
    assert lam22[0] == pytest.approx(full.modes.kappa[0] * R, rel=1e-7)


def test_motion_force_history_of_the_sine_is_the_sine_history(half_full):
    """compare.theory.motion_force_history (any motion object of sloshcase.motion) against the
    closed form of the impulsive start and against the ramped ODE path of force_history."""
    from sloshcase import motion as sm

    m = half_full.modes
    t = np.linspace(0.0, 4.0, 801)
    closed, j0 = th.force_history(m, t, 0.015, 1.0, 0.94)
    got, j1 = th.motion_force_history(m, t, sm.SineMotion(0.015, 1.0), 0.94)
    assert np.abs(got - closed).max() < 1e-6 * np.abs(closed).max() and j1 == pytest.approx(j0, rel=1e-12)
    ramped, _ = th.force_history(m, t, 0.015, 1.0, 0.94, ramp_time=0.7)
    got, j2 = th.motion_force_history(m, t, sm.SineMotion(0.015, 1.0, ramp_time=0.7), 0.94)
    assert np.abs(got - ramped).max() < 1e-6 * np.abs(ramped).max() and j2 == 0.0


def test_motion_force_history_of_a_table_and_a_phase(half_full, tmp_path):
    """A table of the crest start A cos(omega t) (h = 5 ms) gives the theory of the phase-pi/2 sine; the
    start from rest has no impulse.  A heave column is refused (linear sway theory)."""
    from sloshcase import motion as sm

    m = half_full.modes
    w = 2 * math.pi * 1.0
    tt = np.round(np.arange(0.0, 3.0 + 0.0025, 0.005), 12)
    table = sm.TableMotion(list(tt), list(0.015 * np.cos(w * tt)))
    t = np.linspace(0.0, 3.0, 601)
    ref, j_ref = th.motion_force_history(m, t, sm.SineMotion(0.015, 1.0, phase=math.pi / 2), 0.94)
    got, j = th.motion_force_history(m, t, table, 0.94)
    assert j_ref == pytest.approx(0.0, abs=1e-12)
    # the table's start is the spline's v(0) (5e-7 m/s here: its end-interval error), not exactly 0
    v0 = table.state(0.0)[1]
    assert abs(v0) < 1e-4 * 0.015 * w
    assert j == pytest.approx(-0.94 * (m.liquid_mass - m.modal_mass.sum()) * v0, rel=1e-12)
    # spline acceleration error ~ 3/8 h^2 A w^4 ~ 2e-4 m/s^2 against A w^2 = 0.59 m/s^2
    assert np.abs(got - ref).max() < 2e-3 * np.abs(ref).max()
    heave = sm.TableMotion(list(tt), list(0 * tt), list(0.001 * tt))
    with pytest.raises(ValueError, match="heave"):
        th.motion_force_history(m, t, heave, 0.94)


def test_steady_theory_refuses_a_table(tmp_path):
    from compare import score
    from sloshcase.config import ConfigError

    p = tmp_path / "m.csv"
    p.write_text("t,x\n0,0\n1,0.001\n2,0\n3,0.001\n")
    with pytest.raises(ConfigError, match="needs a sine of phase 0.*motion_force_history"):
        score.theory_point({"motion": {"kind": "table", "table": str(p)}, "time": {"t_end": 3.0}}, 1.0)


def test_cli_refuses_a_table_config_without_a_sine(tmp_path, capsys):
    (tmp_path / "m.csv").write_text("t,x\n0,0\n1,0.001\n2,0\n3,0.001\n")
    cfg = tmp_path / "c.toml"
    cfg.write_text('case = "cylinder_sway_2d"\n[motion]\nkind = "table"\ntable = "m.csv"\n')
    assert cli_main(["theory", "--config", str(cfg), "--levels", "2", "--modes", "2"]) == 2
    assert "motion.kind = 'table'" in capsys.readouterr().err
    assert cli_main(["theory", "--config", str(cfg), "--amplitude", "0.01", "--freq", "1.0", "--levels", "2",
                     "--modes", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["case"]["amplitude_m"] == 0.01
