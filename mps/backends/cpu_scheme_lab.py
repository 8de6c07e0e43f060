"""Prototype CPU loops of the accuracy search (issue 11; docs/accuracy-search.md).  2D only.

Selected by [mps] options that are off by default (the paper's scheme is untouched):

* ``mps.gradient = "difference"``: u = u* - dt/rho (D/n0) sum_j (P_j - P_i) W r_ij / r^2
* ``mps.gradient = "corrected"``: u = u* - dt/rho (1/n0) C_i sum_j (P_j - P_i) W r_ij / r^2,
  C_i = [(1/n0) sum_j W r_ij (x) r_ij / r^2]^-1 (Khayyer & Gotoh 2011; Duan et al. 2018), with the
  fallback of :func:`mps.physics.kernels.corrective_inverse_2d` at sparse neighbourhoods.
* ``mps.gradient = "corrected_stab"``: the corrected gradient plus the repulsive part of the
  CMPS gradient (Khayyer & Gotoh 2008 CEJ 50:179), (D/n0) 2 (P_i - Phat_i) S_i with Phat_i the
  minimum of P over i and its neighbours and S_i = sum_j W r_ij / r^2: the (P_i + P_j) form's
  lattice-stabilising term 2 P_i S_i with the hydrostatic level (~rho g depth) taken out, so its
  stiffness scales with rho g re instead of rho g depth.
  None of the three is pairwise antisymmetric: the reaction force of mps.step is then approximate (the
  wall-pressure integral Fx_wp stays exact in form).
* ``mps.shift = "fickian" | "ops"`` with ``mps.shift_coef`` = A: after the correction,
  dr_i = -A l0^2 S_i, S_i = (D/n0) sum_j W r_ij / r^2 (fluid, walls and dummies as neighbours), capped at
  0.05 l0 (Lind et al. 2012 JCP 231:1499, Fickian form with D = A l0^2 per step); "ops" keeps only
  the tangential part (I - n n) dr for surface particles and fluid particles with a surface
  neighbour, n = F / |F| of eq. (8) (Khayyer, Gotoh & Shimizu 2017 JCP 332:236).  Velocities are
  not re-interpolated (the shift is small per step).

Each loop runs over particles i (prange), gathers over j, writes entry i only.
"""
import math

from numba import njit, prange

from ..physics.kernels import FLUID, corrective_inverse_2d, gradient_coef_diff, shift_cap, weight

GRADIENTS = {"symmetric": 0, "difference": 1, "corrected": 2, "corrected_stab": 3}
SHIFTS = {"none": 0, "fickian": 1, "ops": 2}


@njit(parallel=True, cache=True)
def pressure_correct_lab(pos, vel, p, ptype, ptr, idx, re_n, n0, dim, rho, dt, mode, fallback_det, fwall, pos_out):
    """Eq. (4)'s correction with the difference (mode 1) or corrected (mode 2) gradient; x-z plane."""
    d_over_n0 = dim / n0
    for i in prange(pos.shape[0]):
        if ptype[i] != FLUID:
            for a in range(3):
                fwall[i, a] = 0.0
                pos_out[i, a] = pos[i, a]
            continue
        gx = 0.0
        gz = 0.0
        wx = 0.0
        wz = 0.0
        mxx = 0.0
        mxz = 0.0
        mzz = 0.0
        sx = 0.0
        sz = 0.0
        pmin = p[i]
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            dx = pos[j, 0] - pos[i, 0]
            dz = pos[j, 2] - pos[i, 2]
            r2 = dx * dx + dz * dz
            w = weight(math.sqrt(r2), re_n)
            if w == 0.0:
                continue
            c = gradient_coef_diff(p[i], p[j], r2, w)
            gx += c * dx
            gz += c * dz
            if ptype[j] != FLUID:
                wx += c * dx
                wz += c * dz
            mxx += w * dx * dx / r2
            mxz += w * dx * dz / r2
            mzz += w * dz * dz / r2
            sx += w * dx / r2
            sz += w * dz / r2
            if p[j] < pmin:
                pmin = p[j]
        if mode >= 2:
            cxx, cxz, czz = corrective_inverse_2d(mxx / n0, mxz / n0, mzz / n0, dim, fallback_det)
            stab = 2.0 * d_over_n0 * (p[i] - pmin) if mode == 3 else 0.0
            sx, sz = (cxx * gx + cxz * gz) / n0 + stab * sx, (cxz * gx + czz * gz) / n0 + stab * sz
            fx = (cxx * wx + cxz * wz) / n0
            fz = (cxz * wx + czz * wz) / n0
        else:
            sx = d_over_n0 * gx
            sz = d_over_n0 * gz
            fx = d_over_n0 * wx
            fz = d_over_n0 * wz
        s = dt / rho
        vel[i, 0] -= s * sx
        vel[i, 2] -= s * sz
        pos_out[i, 0] = pos[i, 0] - dt * s * sx
        pos_out[i, 1] = pos[i, 1]
        pos_out[i, 2] = pos[i, 2] - dt * s * sz
        fwall[i, 0] = fx
        fwall[i, 1] = 0.0
        fwall[i, 2] = fz


@njit(parallel=True, cache=True)
def shift_lab(pos, ptype, surf, ptr, idx, re_n, d_over_n0, l0, coef, mode, pos_out):
    """Fickian shift dr = -A l0^2 S_i of fluid particles (mode 1), tangential only near the surface
    (mode 2, OPS); results into pos_out (neighbours are read at the unshifted positions)."""
    for i in prange(pos.shape[0]):
        pos_out[i, 0] = pos[i, 0]
        pos_out[i, 1] = pos[i, 1]
        pos_out[i, 2] = pos[i, 2]
        if ptype[i] != FLUID:
            continue
        sx = 0.0
        sz = 0.0
        fx = 0.0
        fz = 0.0
        near = surf[i] != 0
        for k in range(ptr[i], ptr[i + 1]):
            j = idx[k]
            dx = pos[j, 0] - pos[i, 0]
            dz = pos[j, 2] - pos[i, 2]
            r2 = dx * dx + dz * dz
            if r2 == 0.0:
                continue
            r = math.sqrt(r2)
            w = weight(r, re_n)
            if w == 0.0:
                continue
            sx += w * dx / r2
            sz += w * dz / r2
            fx -= w * dx / r
            fz -= w * dz / r
            if surf[j] != 0 and ptype[j] == FLUID:
                near = True
        ddx = -coef * l0 * l0 * d_over_n0 * sx
        ddz = -coef * l0 * l0 * d_over_n0 * sz
        if mode == 2 and near:
            fm = math.sqrt(fx * fx + fz * fz)
            if fm > 0.0:
                nx = fx / fm
                nz = fz / fm
                dn = ddx * nx + ddz * nz
                ddx -= dn * nx
                ddz -= dn * nz
        c = shift_cap(ddx, ddz, l0)
        pos_out[i, 0] = pos[i, 0] + c * ddx
        pos_out[i, 2] = pos[i, 2] + c * ddz
