"""Initial particle layouts of the tanks (pure numpy; no solver state).

Conventions (SPEC section 2): x = sway, y = tank axis, z = up; origin on the tank axis at
mid-length (box: at the centre of the box).  2D layouts live in the x-z plane with y = 0.

The *physical* wall lies half a spacing inside the first wall layer: the fluid lattice is the
set of cell centres (cells of size l0) inside the tank, the wall layer sits at distance l0/2
outside the physical wall, and ``dummy_layers`` more layers follow at spacing l0.  On the curved
wall of the cylinder the layers are rings (radius R + (k + 1/2) l0, arc spacing close to l0), so
a near-wall fluid particle sees a neighbourhood close to the full lattice.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class Layout:
    """Particles of one tank at t = 0, in the tank frame.

    fluid   (Nf, 3) positions [m]
    wall    (Nw, 3) positions of wall (layer 0) and dummy (layer >= 1) particles [m]
    layer   (Nw,)   0 = wall particle (pressure solved), k >= 1 = k-th dummy layer
    normal  (Nw, 3) outward unit normal of the physical wall next to the particle
    area    (Nw,)   wall area represented by a layer-0 particle [m^2, or m per metre in 2D]; 0 elsewhere
    parent  (Nw,)   index (into wall) of the nearest layer-0 particle (dummy pressure source)
    """

    fluid: np.ndarray
    wall: np.ndarray
    layer: np.ndarray
    normal: np.ndarray
    area: np.ndarray
    parent: np.ndarray = None
    relax_stats: dict = None  # near-wall n/n0 before/after the initial packing (mps.cases.relax)
    velocity: np.ndarray = None  # (Nf, 3) initial fluid velocity [m/s] (None = at rest; standing_wave)

    def __post_init__(self):
        if self.parent is None:
            w0 = np.flatnonzero(self.layer == 0)
            _, k = cKDTree(self.wall[w0]).query(self.wall)
            self.parent = w0[k].astype(np.int64)


def _centred(n_half_extent: float, l0: float) -> np.ndarray:
    """Lattice coordinates +-(i + 1/2) l0 whose centre lies within |x| < extent (symmetric about 0)."""
    m = int(math.ceil(n_half_extent / l0 - 0.5 - 1e-9))
    half = (np.arange(m) + 0.5) * l0
    return np.concatenate([-half[::-1], half])


def _fill_levels(z_bottom: float, z_surface: float, l0: float) -> np.ndarray:
    """z levels of the fluid lattice: the top layer l0/2 below the still surface, down to the last
    cell centre above z_bottom (a partial cell at the bottom keeps its centre; the caller clips
    by the wall).  Counting whole cells only left the lowest rows of a 3D end cap empty when
    R / l0 is not an integer, and fluid leaked out through that hole."""
    m = int(math.ceil((z_surface - z_bottom) / l0 - 0.5 - 1e-9))
    return z_surface - (np.arange(max(m, 0)) + 0.5) * l0


# ----------------------------------------------------------------------------- cylinder


def _rings(radius: float, l0: float, layers: int):
    """Rings k = 0..layers at R + (k + 1/2) l0, points symmetric about x = 0 (one at the bottom)."""
    out = []
    for k in range(layers + 1):
        rk = radius + (k + 0.5) * l0
        nk = max(8, int(round(2 * math.pi * rk / l0)))
        th = -0.5 * math.pi + 2 * math.pi * np.arange(nk) / nk
        out.append((k, rk, nk, th))
    return out


def cylinder_fluid_2d(radius: float, fill: float, l0: float) -> np.ndarray:
    z_s = -radius + 2 * radius * fill
    xs = _centred(radius, l0)
    zs = _fill_levels(-radius, z_s, l0)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    keep = X**2 + Z**2 <= radius**2
    pts = np.zeros((int(keep.sum()), 3))
    pts[:, 0], pts[:, 2] = X[keep], Z[keep]
    return pts


def cylinder_2d(radius: float, fill: float, l0: float, dummy_layers: int) -> Layout:
    """x-z cross-section of the horizontal cylinder, filled to depth fill * 2R."""
    fluid = cylinder_fluid_2d(radius, fill, l0)
    wall, layer, normal, area = [], [], [], []
    for k, rk, nk, th in _rings(radius, l0, dummy_layers):
        c, s = np.cos(th), np.sin(th)
        wall.append(np.stack([rk * c, np.zeros(nk), rk * s], axis=1))
        normal.append(np.stack([c, np.zeros(nk), s], axis=1))
        layer.append(np.full(nk, k))
        area.append(np.full(nk, 2 * math.pi * radius / nk if k == 0 else 0.0))
    return Layout(fluid, np.concatenate(wall), np.concatenate(layer), np.concatenate(normal), np.concatenate(area))


def cylinder_3d(radius: float, length: float, fill: float, l0: float, dummy_layers: int) -> Layout:
    """Horizontal cylinder with flat end caps at y = +-L/2, axis along y."""
    f2 = cylinder_fluid_2d(radius, fill, l0)
    # y layers fill the length exactly (spacing L / round(L / l0)), so that the lateral wall rings,
    # which sit at the same y, continue into the end caps without a hole (with +-(i + 1/2) l0
    # layers an odd L / l0 left a 1.5 l0 gap next to each cap, and fluid leaked out there)
    ny = max(1, int(round(length / l0)))
    ys = -length / 2 + (np.arange(ny) + 0.5) * (length / ny)
    fluid = np.repeat(f2, len(ys), axis=0)
    fluid[:, 1] = np.tile(ys, len(f2))
    y_in = ys
    caps = [(k, length / 2 + (k + 0.5) * l0) for k in range(dummy_layers + 1)]
    wall, layer, normal, area = [], [], [], []
    # lateral rings, continued over the thickness of the caps
    y_all = [(y, 0) for y in y_in] + [(s * yc, k) for k, yc in caps for s in (-1.0, 1.0)]
    for k, rk, nk, th in _rings(radius, l0, dummy_layers):
        c, s = np.cos(th), np.sin(th)
        for y, kc in y_all:
            wall.append(np.stack([rk * c, np.full(nk, y), rk * s], axis=1))
            normal.append(np.stack([c, np.zeros(nk), s], axis=1))
            layer.append(np.full(nk, max(k, kc)))
            a = 2 * math.pi * radius / nk * l0 if (k == 0 and kc == 0) else 0.0
            area.append(np.full(nk, a))
    # end caps: the x-z lattice of cell centres inside the circle (full, not only the wet part)
    xs = _centred(radius, l0)
    zs = np.concatenate([_fill_levels(-radius, -radius + 2 * radius * fill, l0),
                         (-radius + 2 * radius * fill) + (np.arange(int(2 * radius / l0) + 1) + 0.5) * l0])
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    keep = X**2 + Z**2 <= radius**2
    disc = np.stack([X[keep], Z[keep]], axis=1)
    for k, yc in caps:
        for sgn in (-1.0, 1.0):
            m = len(disc)
            wall.append(np.stack([disc[:, 0], np.full(m, sgn * yc), disc[:, 1]], axis=1))
            nrm = np.zeros((m, 3))
            nrm[:, 1] = sgn
            normal.append(nrm)
            layer.append(np.full(m, k))
            area.append(np.full(m, l0 * l0 if k == 0 else 0.0))
    return Layout(fluid, np.concatenate(wall), np.concatenate(layer), np.concatenate(normal), np.concatenate(area))


# ----------------------------------------------------------------------------- box


def box(width: float, height: float, length: float, dim: int, l0: float, dummy_layers: int,
        fluid_box: tuple) -> Layout:
    """Rectangular tank |x| <= W/2, |z| <= H/2 (|y| <= L/2 in 3D); fluid fills the axis-aligned
    region ``fluid_box`` = ((x0, x1), (y0, y1), (z0, z1)) in tank coordinates."""
    l = dummy_layers + 1
    nx, nz = int(round(width / l0)), int(round(height / l0))
    ny = int(round(length / l0)) if dim == 3 else 1
    ix = np.arange(-l, nx + l)
    iz = np.arange(-l, nz + l)
    iy = np.arange(-l, ny + l) if dim == 3 else np.array([0])
    I, J, K = np.meshgrid(ix, iy, iz, indexing="ij")
    I, J, K = I.ravel(), J.ravel(), K.ravel()
    x = -width / 2 + (I + 0.5) * l0
    z = -height / 2 + (K + 0.5) * l0
    y = -length / 2 + (J + 0.5) * l0 if dim == 3 else np.zeros_like(x, dtype=float)
    # distance (in layers) outside the box along each axis: 0 inside
    ox = np.maximum(np.maximum(-I, I - (nx - 1)), 0)
    oz = np.maximum(np.maximum(-K, K - (nz - 1)), 0)
    oy = np.maximum(np.maximum(-J, J - (ny - 1)), 0) if dim == 3 else np.zeros_like(ox)
    outside = np.maximum(np.maximum(ox, oy), oz)
    pts = np.stack([x, y, z], axis=1)
    inside = outside == 0
    (x0, x1), (y0, y1), (z0, z1) = fluid_box
    fl = inside & (x > x0) & (x < x1) & (z > z0) & (z < z1)
    if dim == 3:
        fl &= (y > y0) & (y < y1)
    wm = ~inside
    wall = pts[wm]
    layer = outside[wm] - 1
    # outward normal and area for layer-0 particles on a face (not on an edge or corner)
    nrm = np.zeros_like(wall)
    ax_out = np.stack([np.sign(np.where(ox[wm] > 0, I[wm] - nx / 2, 0)),
                       np.sign(np.where(oy[wm] > 0, J[wm] - ny / 2, 0)),
                       np.sign(np.where(oz[wm] > 0, K[wm] - nz / 2, 0))], axis=1)
    on_face = (np.count_nonzero(ax_out, axis=1) == 1) & (layer == 0)
    nrm[:] = ax_out
    lens = np.linalg.norm(nrm, axis=1)
    nrm[lens > 0] /= lens[lens > 0, None]
    area = np.where(on_face, l0 ** (dim - 1), 0.0)
    return Layout(pts[fl], wall, layer, nrm, area)
