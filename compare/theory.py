r"""Linear potential-flow sloshing theory for sway of a horizontal circular cylinder (any fill) and
of a rectangular (box) tank: natural frequencies, modal (convective) masses, forced force amplitude
and the force history of an impulsive or ramped start.  SPEC section 5.

Problem (per metre of tank length; the 3D tank with flat end caps swayed perpendicular to its axis
is exactly this 2D problem times L, SPEC 5).  Liquid region Omega of the cross-section, wetted wall
Sigma, still free surface Gamma_0 (z = z0, |x| < b), outward normal n, kappa = omega^2 / g:

    lap phi = 0 in Omega,   d phi/dn = 0 on Sigma,   d phi/dz = kappa phi on Gamma_0.

Sway x_T(t) excites only the modes odd in x.  Write the inertial-frame potential as
Phi = x_T'(t) x + sum_n beta_n(t) phi_n; the wall condition d Phi/dn = x_T' n_x holds term by term,
and the linear free-surface condition Phi_tt + g Phi_z = 0 projected on the (Gamma_0-orthogonal)
modes gives, with b_n = beta_n + c_n x_T' and c_n = int_G0 x phi_n dx / int_G0 phi_n^2 dx,

    b_n'' + omega_n^2 b_n = omega_n^2 c_n x_T'.

The force of the liquid on the tank, F_x = -rho int_Sigma Phi_t n_x ds, follows from two Green
identities: int_Sigma x n_x ds = S (section area) and int_Sigma phi_n n_x ds = kappa_n int_G0 x phi_n dx.
In terms of the relative modal displacement w_n = -b_n' / (omega_n^2 c_n) (the "sloshing mass"
coordinate of the equivalent mechanical model),

    w_n'' + 2 zeta_n omega_n w_n' + omega_n^2 w_n = -x_T'',
    F_x = -m_L x_T'' - sum_n m_n w_n''                       (force = -d/dt liquid momentum)

with the liquid mass m_L = rho S and the modal mass

    m_n = rho kappa_n (int_G0 x phi_n dx)^2 / int_G0 phi_n^2 dx
        = rho (int_Sigma phi_n n_x ds)^2 / (kappa_n int_G0 phi_n^2 dx)          [kg/m].

(zeta_n is an optional modal damping ratio, added to the exact undamped equation.)  Steady state
of x_T = A sin(omega t), F_x = Re(F e^{i omega t}) with

    |F| = m_L omega^2 A | 1 + sum_n (m_n/m_L) omega^2 / (omega_n^2 - omega^2 + 2 i zeta_n omega_n omega) |.

Limits: omega -> 0 gives the rigid body m_L omega^2 A; omega -> infinity gives (m_L - sum m_n)
omega^2 A = m_0 omega^2 A, m_0 being the "impulsive" mass of the frozen-surface (phi = 0 on Gamma_0)
problem, m_0 = rho int |grad psi|^2 with psi harmonic, psi = 0 on Gamma_0, d psi/dn = n_x on Sigma.
Completeness of the modes gives the sum rule m_0 + sum_n m_n = m_L (checked numerically).

Method.  The modes are computed on the half section (phi = 0 on x = 0) with isoparametric P2 finite
elements (``compare.fem``): the interior unknowns are condensed onto the free surface (a discrete
Dirichlet-to-Neumann map), leaving a small dense generalised eigenproblem S phi = kappa M phi.
Levels of nested uniform refinement give the convergence, and Richardson extrapolation of the last
three levels gives the value and its error estimate (``compare.convergence``).  At 50 % fill the
observed order is about 4 and the default levels converge lambda_1 to ~1e-8.

Reference values: half-full circle lambda_1 = omega_1^2 R / g = 1.3557 (McIver 1989, J. Fluid Mech.
201: 243-257; quoted by Faltinsen & Timokha, "Sloshing", CUP 2009); box tank omega_n^2 =
g k_n tanh(k_n h), k_n = n pi / W, n odd, m_n / m_L = 8 W tanh(k_n h) / ((n pi)^3 h)
(Graham & Rodriguez 1952; Abramson 1966, NASA SP-106; derived again in ``box_modes``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from . import fem
from .convergence import Extrapolation, richardson

G_DEFAULT = 9.81      # m/s^2
RHO_DEFAULT = 1000.0  # kg/m^3


# --------------------------------------------------------------------------- geometry

def segment_area(radius: float, fill: float) -> float:
    """Area [m^2] of a circle of ``radius`` [m] filled to depth h = 2 R fill (circular segment)."""
    if not 0.0 < fill < 1.0:
        raise ValueError(f"fill must be in (0, 1), got {fill!r}")
    h = 2.0 * radius * fill
    return radius ** 2 * math.acos((radius - h) / radius) \
        - (radius - h) * math.sqrt(2.0 * radius * h - h * h)


def free_surface_half_width(radius: float, fill: float) -> float:
    """Half-width b [m] of the still free surface."""
    z0 = radius * (2.0 * fill - 1.0)
    return math.sqrt(radius * radius - z0 * z0)


# --------------------------------------------------------------------------- modes of one mesh

@dataclass(frozen=True)
class Modes:
    """Sway-excited (odd in x) sloshing modes of one cross-section, per metre of length.

    kappa [1/m]: omega_n^2 / g, ascending; modal_mass [kg/m]: m_n; liquid_mass [kg/m]: rho S;
    impulsive_mass [kg/m]: m_0 (frozen-surface mass); rho [kg/m^3]; g [m/s^2].
    """
    kappa: np.ndarray
    modal_mass: np.ndarray
    liquid_mass: float
    impulsive_mass: float
    rho: float
    g: float

    @property
    def omega(self) -> np.ndarray:
        """Natural circular frequencies omega_n [rad/s]."""
        return np.sqrt(self.g * self.kappa)

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2.0 * math.pi)

    @property
    def mass_fraction(self) -> np.ndarray:
        return self.modal_mass / self.liquid_mass


def fe_modes(mesh: fem.Mesh2, n_modes: int, rho: float = RHO_DEFAULT, g: float = G_DEFAULT,
             liquid_area: float | None = None) -> Modes:
    """Solve the half-section Steklov problem on ``mesh``; return the first ``n_modes`` odd modes.

    liquid_area [m^2]: the exact full-section area for m_L (default: the meshed area).
    """
    K = fem.stiffness(mesh).tocsc()
    M = fem.line_mass(mesh.nodes, mesh.surface).tocsc()
    surf = np.unique(mesh.surface)
    sym = np.unique(mesh.symmetry)
    s_idx = np.setdiff1d(surf, sym)                      # free-surface unknowns (phi(0) = 0)
    i_idx = np.setdiff1d(np.arange(mesh.n_nodes), np.union1d(surf, sym))
    if n_modes > len(s_idx) - 2:
        raise ValueError(f"mesh too coarse for {n_modes} modes ({len(s_idx)} surface unknowns)")
    k_ii = K[i_idx][:, i_idx].tocsc()
    k_is_sparse = K[i_idx][:, s_idx].tocsc()
    lu = spla.splu(k_ii)
    m_s = M[s_idx][:, s_idx].toarray()
    if 3 * n_modes >= len(s_idx) or len(s_idx) <= 150:
        # Dense: condense onto the surface (discrete Dirichlet-to-Neumann map), all modes at once.
        k_is = k_is_sparse.toarray()
        schur = K[s_idx][:, s_idx].toarray() - np.asarray(k_is_sparse.T @ lu.solve(k_is))
        schur = 0.5 * (schur + schur.T)
        kappa, vec = sla.eigh(schur, m_s, subset_by_index=[0, n_modes - 1])   # vec^T M vec = 1
    else:
        # Sparse: shift-invert Lanczos about 0 on the whole system (M is zero off the surface).
        f_idx = np.concatenate([i_idx, s_idx])
        k_ff = K[f_idx][:, f_idx].tocsc()
        m_ff = M[f_idx][:, f_idx].tocsc()
        kappa, v = spla.eigsh(k_ff, k=n_modes, M=m_ff, sigma=0.0, which="LM", tol=1e-13)
        order = np.argsort(kappa)
        kappa = kappa[order]
        vec = v[len(i_idx):, order]
        vec = vec / np.sqrt(np.einsum("in,ij,jn->n", vec, m_s, vec))
    xs = mesh.nodes[s_idx, 0]
    i_half = xs @ m_s @ vec                                # int_{0}^{b} x phi_n dx
    # Full section: int x phi = 2 i_half, int phi^2 = 2 -> m_n = rho kappa (2 i_half)^2 / 2.
    modal = 2.0 * rho * kappa * i_half ** 2
    # Frozen-surface (impulsive) mass: psi = x - phi~, phi~ harmonic, = x on Gamma_0, Neumann walls.
    x_all = mesh.nodes[:, 0]
    phit = np.zeros(mesh.n_nodes)
    phit[s_idx] = xs
    phit[i_idx] = -lu.solve(k_is_sparse @ xs)
    psi = x_all - phit
    impulsive = 2.0 * rho * float(psi @ (K @ psi))
    area = liquid_area if liquid_area is not None else 2.0 * fem.area(mesh)
    return Modes(kappa=kappa, modal_mass=modal, liquid_mass=rho * area,
                 impulsive_mass=impulsive, rho=rho, g=g)


# --------------------------------------------------------------------------- converged theory

@dataclass(frozen=True)
class Discretisation:
    """FE settings: coarse element size h0 = radius * h0_over_size, ``levels`` uniform refinements
    (levels + 1 meshes, the last three used for Richardson), mesh grading at the contact point."""
    h0_over_size: float = 0.25
    levels: int = 3
    corner_factor: float = 0.25


@dataclass
class Theory:
    """Converged linear theory of one cross-section (per metre) with its convergence record.

    modes: Modes with the extrapolated kappa_n and m_n; levels: Modes of each FE level;
    convergence: quantity name -> Extrapolation; case: description of the section.
    """
    modes: Modes
    levels: list[Modes]
    convergence: dict[str, Extrapolation]
    case: dict = field(default_factory=dict)
    h: list[float] = field(default_factory=list)


def _converge(meshes, n_modes, rho, g, area, scale) -> Theory:
    levels = [fe_modes(m, n_modes, rho, g, area) for m in meshes]
    conv: dict[str, Extrapolation] = {}
    kappa = np.empty(n_modes)
    mass = np.empty(n_modes)
    for n in range(n_modes):
        conv[f"lambda_{n + 1}"] = richardson([lv.kappa[n] * scale for lv in levels])
        conv[f"mass_fraction_{n + 1}"] = richardson([lv.mass_fraction[n] for lv in levels])
        kappa[n] = conv[f"lambda_{n + 1}"].value / scale
        mass[n] = conv[f"mass_fraction_{n + 1}"].value * levels[-1].liquid_mass
    conv["impulsive_mass_fraction"] = richardson(
        [lv.impulsive_mass / lv.liquid_mass for lv in levels])
    modes = Modes(kappa=kappa, modal_mass=mass, liquid_mass=levels[-1].liquid_mass,
                  impulsive_mass=conv["impulsive_mass_fraction"].value * levels[-1].liquid_mass,
                  rho=rho, g=g)
    return Theory(modes=modes, levels=levels, convergence=conv, h=[m.h for m in meshes])


def cylinder_theory(radius: float, fill: float, n_modes: int = 6, rho: float = RHO_DEFAULT,
                    g: float = G_DEFAULT, disc: Discretisation = Discretisation()) -> Theory:
    """Converged sway modes of a horizontal circular cylinder of ``radius`` [m] at ``fill``
    (depth / diameter).  lambda_n = kappa_n R = omega_n^2 R / g in ``convergence``."""
    if radius <= 0.0:
        raise ValueError(f"radius must be > 0, got {radius!r}")
    meshes = fem.circle_segment_meshes(radius, fill, radius * disc.h0_over_size, disc.levels,
                                       disc.corner_factor)
    th = _converge(meshes, n_modes, rho, g, segment_area(radius, fill), radius)
    th.case = {"shape": "cylinder", "radius_m": radius, "fill": fill,
               "lambda_definition": "omega_n^2 R / g"}
    return th


def box_fe_theory(width: float, depth: float, n_modes: int = 6, rho: float = RHO_DEFAULT,
                  g: float = G_DEFAULT, disc: Discretisation = Discretisation()) -> Theory:
    """The same FE method on a box section (to check it against ``box_modes``).
    lambda_n = kappa_n W / 2 in ``convergence``."""
    meshes = fem.box_meshes(width, depth, 0.5 * width * disc.h0_over_size, disc.levels)
    th = _converge(meshes, n_modes, rho, g, width * depth, width / 2)
    th.case = {"shape": "box", "width_m": width, "depth_m": depth, "method": "fe",
               "lambda_definition": "omega_n^2 (W/2) / g"}
    return th


def box_modes(width: float, depth: float, n_modes: int = 6, rho: float = RHO_DEFAULT,
              g: float = G_DEFAULT) -> Modes:
    """Closed form for a rectangular tank of ``width`` [m] (sway direction) filled to ``depth`` [m].

    phi_n = cos(k_n (x + W/2)) cosh(k_n (z + h)) / cosh(k_n h), k_n = n pi / W, n = 1, 3, 5, ...
    kappa_n = k_n tanh(k_n h); int_G0 phi_n^2 = W/2; int_G0 x phi_n = -2 / k_n^2, hence
    m_n = rho kappa_n (2/k_n^2)^2 / (W/2) = 8 rho tanh(k_n h) / (k_n^3 W) and
    m_n / m_L = 8 W tanh(k_n h) / ((n pi)^3 h).  The impulsive mass is m_L - sum over all odd n
    (the series is summed to convergence here).
    """
    if width <= 0.0 or depth <= 0.0:
        raise ValueError(f"box width and depth must be > 0, got {width!r}, {depth!r}")
    n = 2 * np.arange(n_modes) + 1
    k = n * math.pi / width
    kappa = k * np.tanh(k * depth)
    m_l = rho * width * depth
    modal = 8.0 * rho * np.tanh(k * depth) / (k ** 3 * width)
    n_all = 2 * np.arange(200000) + 1
    k_all = n_all * math.pi / width
    total = np.sum(8.0 * rho * np.tanh(k_all * depth) / (k_all ** 3 * width))
    return Modes(kappa=kappa, modal_mass=modal, liquid_mass=m_l, impulsive_mass=m_l - total,
                 rho=rho, g=g)


# --------------------------------------------------------------------------- forced response

def transfer(modes: Modes, omega, zeta=0.0) -> np.ndarray:
    """Complex H(omega) = 1 + sum_n (m_n/m_L) omega^2 / (omega_n^2 - omega^2 + 2 i zeta_n omega_n omega).

    Steady force of x_T = A sin(omega t): F_x(t) = m_L omega^2 A |H| sin(omega t + arg H); for
    zeta = 0, F_x = m_L omega^2 A H sin(omega t).  Modes beyond those given are treated as rigidly
    attached (their omega_n >> omega).  Returns inf at an undamped exact resonance.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), modes.kappa.shape)
    wn = modes.omega
    den = wn[None, :] ** 2 - w[:, None] ** 2 + 2j * zeta[None, :] * wn[None, :] * w[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(den == 0, np.inf, modes.mass_fraction[None, :] * w[:, None] ** 2 / den)
    return 1.0 + terms.sum(axis=1)


def resonant_mode(modes: Modes, omega: float, rtol: float = 1e-9) -> int | None:
    """Index n (0-based) of a mode with |omega - omega_n| <= rtol omega_n, else None."""
    hit = np.nonzero(np.abs(modes.omega - omega) <= rtol * modes.omega)[0]
    return int(hit[0]) if len(hit) else None


def force_amplitude(modes: Modes, frequency_hz, amplitude: float, length: float = 1.0,
                    zeta=0.0) -> np.ndarray:
    """Steady lateral force amplitude |F| [N] for sway A sin(2 pi f t), tank length ``length`` [m].

    inf at an undamped exact resonance (|omega - omega_n| <= 1e-9 omega_n)."""
    w = 2.0 * math.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    amp = length * modes.liquid_mass * w ** 2 * amplitude * np.abs(transfer(modes, w, zeta))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), modes.kappa.shape)
    for i, wi in enumerate(w):
        n = resonant_mode(modes, wi)
        if n is not None and zeta[n] == 0.0:
            amp[i] = math.inf
    return amp


def force_phase(modes: Modes, frequency_hz, zeta=0.0) -> np.ndarray:
    """Phase [rad] of the steady force relative to the tank displacement A sin(omega t):
    F_x = |F| sin(omega t + phase); 0 below the first resonance, pi just above it (undamped)."""
    w = 2.0 * math.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    return np.angle(transfer(modes, w, zeta))


# --------------------------------------------------------------------------- start-up transient

def tank_motion(t, amplitude: float, frequency: float, ramp_time: float = 0.0, stop_time: float = 0.0):
    """x_T, x_T', x_T'' [m, m/s, m/s^2] of the tank, element by element from the solvers' own
    ``sloshcase.motion`` (x = A r(t) sin(2 pi f t), its ramp and its stop): one source for the
    formula.  Zero for t < 0."""
    from sloshcase import motion

    t = np.asarray(t, dtype=float)
    flat = t.reshape(-1)
    out = np.zeros((3, flat.size))
    for k, ti in enumerate(flat):
        if ti >= 0.0:
            out[0, k] = motion.sway_displacement(ti, amplitude, frequency, ramp_time, stop_time)
            out[1, k] = motion.sway_velocity(ti, amplitude, frequency, ramp_time, stop_time)
            out[2, k] = motion.sway_acceleration(ti, amplitude, frequency, ramp_time, stop_time)
    x, v, acc = (o.reshape(t.shape) for o in out)
    return x, v, acc


def motion_force_history(modes: Modes, t, motion, length: float = 1.0, zeta=0.0):
    """Linear force history F_x(t) [N] for t > 0 from rest under any prescribed sway ``motion`` (an
    object of ``sloshcase.motion``: ``state(t)`` -> x, v, a; a sine with a phase, or a motion table).

    The same modal equations as :func:`force_history`, driven by the motion's acceleration: the force
    is the convolution of x_T'' with the modal impulse responses, integrated as ODEs
    w_n'' + 2 zeta_n omega_n w_n' + omega_n^2 w_n = -x_T'' from rest, F_x = -m_L x_T'' - sum m_n w_n''.
    A start with velocity v(0) != 0 is a jump from rest: the modal masses stay at rest (w_n'(0) =
    -v(0)) and the impulse J = -(m_L - sum m_n) v(0) [N s] is returned as the second value.  Only the
    sway (x) of the motion enters: a heave (z column) is not linear sway theory (ValueError)."""
    from scipy.integrate import solve_ivp

    if getattr(motion, "has_heave", False):
        raise ValueError("linear sway theory: the motion table has a z column (heave); theory covers sway (x) only")
    t = np.asarray(t, dtype=float)
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), modes.kappa.shape)
    wn, m = modes.omega, modes.modal_mass
    m_rigid = modes.liquid_mass - m.sum()

    def acc_of(tt):
        return motion.state(tt)[2] if tt >= 0.0 else 0.0

    def rhs(tt, y):
        wv, wd = y[: len(wn)], y[len(wn):]
        return np.concatenate([wd, -acc_of(tt) - 2.0 * zeta * wn * wd - wn ** 2 * wv])

    v0 = motion.state(0.0)[1]
    y0 = np.zeros(2 * len(wn))
    y0[len(wn):] = -v0
    t_eval = np.clip(t, 0.0, None)
    scale = max(abs(v0), motion.speed_bound(), 1e-12)
    f_top = max(getattr(motion, "frequency", 0.0) if motion.kind == "sine" else 0.0, wn.max() / (2 * math.pi))
    sol = solve_ivp(rhs, (0.0, float(t_eval.max())), y0, t_eval=np.unique(t_eval), method="DOP853",
                    rtol=1e-10, atol=1e-12 * scale, max_step=0.05 / f_top)
    ys = np.empty((len(t), 2 * len(wn)))
    for j in range(2 * len(wn)):
        ys[:, j] = np.interp(t_eval, sol.t, sol.y[j])
    wv, wd = ys[:, : len(wn)], ys[:, len(wn):]
    acc = np.array([acc_of(ti) for ti in t])
    wdd = -acc[:, None] - 2.0 * zeta * wn * wd - wn ** 2 * wv
    f = -modes.liquid_mass * acc - wdd @ m
    return length * np.where(t > 0, f, 0.0), -length * m_rigid * v0


def force_history(modes: Modes, t, amplitude: float, frequency: float, length: float = 1.0,
                  ramp_time: float = 0.0, zeta=0.0, stop_time: float = 0.0):
    """Linear force history F_x(t) [N] for t > 0 from rest, x_T as in ``tank_motion``.

    Solves w_n'' + 2 zeta_n omega_n w_n' + omega_n^2 w_n = -x_T'' from rest (u_n = x_T + w_n at rest),
    F_x = -m_L x_T'' - sum m_n w_n''.  An impulsive start (ramp_time = 0) also gives the impulse
    J = -(m_L - sum m_n) A omega [N s] at t = 0 (the first-step spike of SPEC 2), returned as the
    second value (0 for a ramp).  Undamped impulsive start: closed form
    F = m_L w^2 A H(w) sin(w t) - sum_n m_n A w w_n^3 / (w_n^2 - w^2) sin(w_n t).
    """
    t = np.asarray(t, dtype=float)
    w = 2.0 * math.pi * frequency
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), modes.kappa.shape)
    wn = modes.omega
    m = modes.modal_mass
    m_rigid = modes.liquid_mass - m.sum()
    if ramp_time <= 0.0 and np.all(zeta == 0.0) and stop_time <= 0.0:
        if resonant_mode(modes, w) is not None:
            raise ValueError("undamped impulsive start at an exact resonance: force grows without bound")
        f = modes.liquid_mass * w * w * amplitude * np.real(transfer(modes, w))[0] * np.sin(w * t)
        f -= np.sum(m[None, :] * amplitude * w * wn[None, :] ** 3 / (wn ** 2 - w * w)[None, :]
                    * np.sin(wn[None, :] * t[:, None]), axis=1)
        return length * np.where(t > 0, f, 0.0), -length * m_rigid * amplitude * w
    from scipy.integrate import solve_ivp

    def rhs(tt, y):
        _, _, acc = tank_motion(tt, amplitude, frequency, ramp_time, stop_time)
        wv, wd = y[: len(wn)], y[len(wn):]
        return np.concatenate([wd, -acc - 2.0 * zeta * wn * wd - wn ** 2 * wv])

    y0 = np.zeros(2 * len(wn))
    if ramp_time <= 0.0:
        y0[len(wn):] = -amplitude * w      # the modal masses stay at rest at the jump
    t_eval = np.clip(t, 0.0, None)
    sol = solve_ivp(rhs, (0.0, float(t_eval.max())), y0, t_eval=np.unique(t_eval),
                    method="DOP853", rtol=1e-10, atol=1e-12 * amplitude,
                    max_step=0.05 / max(frequency, wn.max() / (2 * math.pi)))
    ys = np.empty((len(t), 2 * len(wn)))
    for j in range(2 * len(wn)):
        ys[:, j] = np.interp(t_eval, sol.t, sol.y[j])
    wv, wd = ys[:, : len(wn)], ys[:, len(wn):]
    _, _, acc = tank_motion(t, amplitude, frequency, ramp_time, stop_time)
    wdd = -acc[:, None] - 2.0 * zeta * wn * wd - wn ** 2 * wv
    f = -modes.liquid_mass * acc - wdd @ m
    impulse = -length * m_rigid * amplitude * w if ramp_time <= 0.0 else 0.0
    return length * np.where(t > 0, f, 0.0), impulse


def sway_force_amplitude(radius: float, fill: float, length: float, amplitude: float, frequency,
                         rho: float = RHO_DEFAULT, g: float = G_DEFAULT, zeta=0.0) -> np.ndarray:
    """One-call steady |F| [N] of a horizontal circular cylinder swayed at ``frequency`` [Hz]
    (for other packages' tests, e.g. an MPS slow-sway check): converged modes, then
    ``force_amplitude``.  inf at an undamped exact resonance."""
    modes = cylinder_theory(radius, fill, 6, rho, g).modes
    return force_amplitude(modes, frequency, amplitude, length, zeta)
