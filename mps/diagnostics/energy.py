"""Energy ledger of the MPS step: kinetic + potential energy of the liquid before/after each stage.

Issue 11 diagnostic.  The backend's stage methods are wrapped (nothing in the step changes), so the
ledger follows whatever scheme ``mps.step.advance`` runs.  Per step and stage it books

    visc    dKE of the viscous increment dt nu <lap u> alone (eq. 2, 5)
    grav    dKE of the gravity increment dt g
    coll    dKE of the collision model
    move    dPE of the explicit move r* = r + dt u*
    pgrad   dKE of the pressure correction u = u* - dt/rho <grad P> (eq. 4)
    pwall   the part of pgrad done by fluid-wall/dummy pairs (sum m u_mid . du_wall, exact split)
    pspur   the part of pgrad done by the spurious 2 P_i S_i term of the (P_i + P_j) gradient,
            S_i = D/n0 sum_j W r_ij / r^2 (the gradient of a unit field); u_mid = (u* + u) / 2
    pcorr   dPE of the position correction r = r* + dt (u - u*)
    shift   dKE + dPE of the shifting stage (mps.shift; zero when it is off)

(energies per metre in 2D, J/m; PE = sum m g z).  grav + move + pgrad + pcorr is the "projection"
group: gravity and the hydrostatic pressure each move ~M g^2 dt^2 per step and cancel there, so only
the group's sum is meaningful for the wave energy.
"""
from __future__ import annotations

import numpy as np

from ..backends import cpu_kernels as K

STAGES = ("visc", "grav", "coll", "move", "pgrad", "pwall", "pspur", "pcorr", "shift")


class EnergyLedger:
    """Wraps a CPU backend's stage methods for one state; ``totals`` accumulates per stage [J/m]."""

    def __init__(self, backend, st):
        self.b, self.st = backend, st
        prm = st.prm
        self.m = prm.rho * prm.volume
        self.g = prm.g
        self.totals = {k: 0.0 for k in STAGES}
        self.step_vals = {k: 0.0 for k in STAGES}
        self._wrap()

    # -- energies ------------------------------------------------------------------------
    def ke(self, vel=None):
        st = self.st
        v = (st.vel if vel is None else vel)[st.fluid]
        return 0.5 * self.m * float(np.sum(v * v))

    def pe(self, pos=None):
        st = self.st
        return self.m * self.g * float(np.sum((st.pos if pos is None else pos)[st.fluid, 2]))

    def energy(self):
        return self.ke() + self.pe()

    def _book(self, k, v):
        self.step_vals[k] += v
        self.totals[k] += v

    def reset_step(self):
        for k in STAGES:
            self.step_vals[k] = 0.0

    # -- wrappers ------------------------------------------------------------------------
    def _wrap(self):
        b, st, led = self.b, self.st, self
        f = st.fluid
        orig_predict, orig_collide, orig_move, orig_correct = b.predict, b.collide, b.move_fluid, b.correct

        def predict(st_, g_vec):
            u0 = st_.vel[f].copy()
            orig_predict(st_, g_vec)
            u1 = st_.vel[f]
            dg = np.asarray(g_vec) * st_.prm.dt
            dv = u1 - u0 - dg  # viscous increment
            uv = u0 + dv
            led._book("visc", 0.5 * led.m * float(np.sum(uv * uv - u0 * u0)))
            led._book("grav", 0.5 * led.m * float(np.sum(u1 * u1 - uv * uv)))

        def collide(st_):
            k0 = led.ke()
            orig_collide(st_)
            led._book("coll", led.ke() - k0)

        def move_fluid(st_):
            p0 = led.pe()
            orig_move(st_)
            led._book("move", led.pe() - p0)

        def correct(st_):
            prm = st_.prm
            pos_star = st_.pos.copy()
            u_star = st_.vel[f].copy()
            p0 = led.pe()
            ones = np.ones(st_.pos.shape[0])
            g1 = np.empty_like(st_.pos)
            K.gradient(pos_star, ones, st_.ptr, st_.idx, prm.re_n, prm.d_over_n0, g1)  # = 2 S_i
            orig_correct(st_)
            u1 = st_.vel[f]
            umid = 0.5 * (u1 + u_star)
            led._book("pgrad", 0.5 * led.m * float(np.sum(u1 * u1 - u_star * u_star)))
            du_wall = -prm.dt / prm.rho * st_.fwall[f]
            led._book("pwall", led.m * float(np.sum(umid * du_wall)))
            du_spur = -prm.dt / prm.rho * st_.p[f, None] * g1[f]
            led._book("pspur", led.m * float(np.sum(umid * du_spur)))
            led._book("pcorr", led.pe() - p0)

        orig_shift = b.shift

        def shift(st_):
            e0 = led.energy()
            orig_shift(st_)
            led._book("shift", led.energy() - e0)

        b.predict, b.collide, b.move_fluid, b.correct, b.shift = predict, collide, move_fluid, correct, shift
