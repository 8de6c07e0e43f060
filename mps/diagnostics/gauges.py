"""Wave gauges from the particles: free-surface elevation at positions fixed to the tank (issue 13).

A gauge at (x_g, y_g) (tank coordinates, ``output.gauges``) reads the top of the liquid column in
the vertical strip |x - x_g| < w (and |y - y_g| < w in 3D), w = l0 (one spacing: at least one
particle column of the lattice lies in it wherever the gauge sits), with x the particle's position
in tank coordinates (its inertial x minus the tank's displacement since t = 0):

    z_s = z_top + l0 / 2,

z_top being the highest fluid particle of the strip that is connected to the column below it:
walking up the strip's particles by height, the column ends at the first vertical gap larger than
2 l0 (a drop or a jet above the surface with air under it is not the surface).  The l0 / 2 is the
particle's own extent: on the initial lattice the top particles sit l0 / 2 below the still level,
so at rest the gauge reads the still level (to the settling of the particles).  Resolution: a
particle method knows the surface to about half a spacing (a particle's top row moves in steps of
l0 as particles cross the strip's edges); a steep wave face within the strip reads its highest point.
A strip with no fluid particle reads NaN (dry).

This is a different measure from the VOF side's (foam_cases: the column integral of alpha, i.e. the
liquid volume per area over the gauge, OpenFOAM's interfaceHeight idea): the two agree for a single
connected surface and differ by the volume of spray and of air entrained under it.
"""
from __future__ import annotations

import numpy as np

GAP = 2.0  # l0, vertical gap that ends the connected column


def surface_elevation(pos: np.ndarray, gauges, l0: float, dim: int, x_offset: float = 0.0) -> list[float]:
    """z_s [m] at each gauge (x_g, y_g) from the fluid particle positions ``pos`` (n, 3) [m]; the
    tank has moved by ``x_offset`` [m] along x since t = 0 (gauges move with it)."""
    out = []
    x = pos[:, 0] - x_offset
    for xg, yg in gauges:
        sel = np.abs(x - xg) < l0
        if dim == 3:
            sel &= np.abs(pos[:, 1] - yg) < l0
        z = np.sort(pos[sel, 2])
        if z.size == 0:
            out.append(float("nan"))
            continue
        gaps = np.flatnonzero(np.diff(z) > GAP * l0)
        top = z[gaps[0]] if gaps.size else z[-1]
        out.append(float(top + 0.5 * l0))
    return out
