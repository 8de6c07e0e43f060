"""Free-surface snapshots of both solvers at matching phases of the tank motion (paper Fig. 5),
rendered off-screen with pyvista (matplotlib + meshio when pyvista is not installed).

MPS VTU: point data ``type`` (0 fluid, 1 wall, 2 dummy), ``pressure``; OpenFOAM (foamToVTK):
``internal.vtu`` with cell data ``alpha.water``.  Both are viewed along the tank axis (x right,
z up); a 3D result is sliced at mid-length (|y| < 2 l0 for particles).
"""
from __future__ import annotations

import os

import math
import re
from pathlib import Path

import numpy as np


def read_pvd(path) -> list[tuple[float, Path]]:
    """(time [s], file) of every dataset of a ParaView collection, sorted by time."""
    p = Path(path)
    text = p.read_text()
    out = []
    for m in re.finditer(r"<DataSet\b([^>]*)/?>", text):
        attrs = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
        if "timestep" in attrs and "file" in attrs:
            out.append((float(attrs["timestep"]), (p.parent / attrs["file"]).resolve()))
    return sorted(out)


def pick(entries, frequency: float, t_last_cycle_start: float, phases=(0.0, 0.25, 0.5, 0.75)):
    """The snapshot nearest to each phase of the cycle starting at ``t_last_cycle_start``.

    Returns [(phase wanted, time, file, phase of the snapshot found)]."""
    out = []
    if not entries:
        return out
    times = np.array([e[0] for e in entries])
    for ph in phases:
        target = t_last_cycle_start + ph / frequency
        i = int(np.argmin(np.abs(times - target)))
        got = (times[i] * frequency) % 1.0
        out.append((ph, float(times[i]), entries[i][1], float(got)))
    return out


def _have_pyvista() -> bool:
    try:
        import pyvista  # noqa: F401
        return True
    except Exception:
        return False


def render(path_in: Path, path_out: Path, solver: str, title: str, radius: float,
           x_shift: float = 0.0, use_pyvista: bool | None = None) -> Path:
    """Render one snapshot to a PNG (x-z view in the tank frame: x - x_shift, x_shift [m] being
    the tank displacement at the snapshot's time)."""
    use_pyvista = _have_pyvista() if use_pyvista is None else use_pyvista
    if use_pyvista:
        try:
            return _render_pyvista(path_in, path_out, solver, title, radius, x_shift)
        except Exception as e:   # fall back, but say so in the title
            title = f"{title} [pyvista failed: {type(e).__name__}]"
    return _render_matplotlib(path_in, path_out, solver, title, radius, x_shift)


def _slab(pts):
    """3D particles within two spacings of mid-length."""
    y = pts[:, 1]
    d = np.median(np.diff(np.unique(np.round(pts[:, 0], 6)))) if len(pts) > 10 else 0.01
    return np.abs(y - np.median(y)) < 2.0 * d


def _mps_points(pts, data):
    typ = np.asarray(data.get("type", np.zeros(len(pts)))).reshape(len(pts), -1)[:, 0]
    keep = typ == 0
    if np.ptp(pts[:, 1]) > 1e-9:       # 3D: a slab at mid-length
        keep &= _slab(pts)
    return keep, typ


_BAR = {"vertical": True, "position_x": 0.86, "position_y": 0.15, "height": 0.7, "width": 0.06,
        "color": "black", "title_font_size": 12, "label_font_size": 11}


def headless_vtk() -> bool:
    """On a machine without a display, make VTK open its EGL (off-screen) window directly: by
    default it tries X first and prints ``vtkXOpenGLRenderWindow ... bad X server connection``
    before falling back to EGL.  An explicit VTK_DEFAULT_OPENGL_WINDOW is left alone.  True when set."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return False
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    return True


def _render_pyvista(path_in, path_out, solver, title, radius, x_shift):
    headless_vtk()
    import pyvista as pv

    pv.OFF_SCREEN = True
    mesh = pv.read(str(path_in))
    if isinstance(mesh, pv.MultiBlock):
        mesh = mesh.combine()
    mesh = mesh.translate((-x_shift, 0.0, 0.0), inplace=False)
    pl = pv.Plotter(off_screen=True, window_size=(720, 560))
    pl.set_background("white")
    circle = pv.Circle(radius=radius, resolution=200).rotate_x(90, inplace=False)
    pl.add_mesh(circle.extract_feature_edges(), color="black", line_width=2)
    if solver == "mps":
        pts = np.asarray(mesh.points)
        keep, typ = _mps_points(pts, {k: mesh.point_data[k] for k in mesh.point_data.keys()})
        wall = (np.asarray(typ) == 1) & (_slab(pts) if np.ptp(pts[:, 1]) > 1e-9 else True)
        if np.any(wall):
            pl.add_mesh(pv.PolyData(pts[wall] * np.array([1.0, 0.0, 1.0])), color="lightgray", point_size=3,
                        render_points_as_spheres=True, lighting=False)
        fluid = pv.PolyData(pts[keep] * np.array([1.0, 0.0, 1.0]))
        if "pressure" in mesh.point_data:
            fluid["pressure [Pa]"] = np.asarray(mesh.point_data["pressure"]).reshape(len(pts), -1)[:, 0][keep]
            pl.add_mesh(fluid, scalars="pressure [Pa]", cmap="viridis", point_size=5,
                        render_points_as_spheres=True, lighting=False, scalar_bar_args=_BAR)
        else:
            pl.add_mesh(fluid, color="royalblue", point_size=4, render_points_as_spheres=True)
    else:
        if "alpha.water" not in mesh.cell_data and "alpha.water" not in mesh.point_data:
            raise KeyError("alpha.water")
        y0 = 0.5 * (mesh.bounds[2] + mesh.bounds[3])
        sl = mesh.slice(normal="y", origin=(0.0, y0, 0.0))
        pl.add_mesh(sl, scalars="alpha.water", cmap="Blues", clim=(0, 1), lighting=False,
                    scalar_bar_args=_BAR)
        try:
            pl.add_mesh(sl.cell_data_to_point_data().contour([0.5], scalars="alpha.water"),
                        color="black", line_width=2)
        except Exception:
            pass
    pl.camera_position = [(0.0, -6.0 * radius, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    pl.camera.parallel_projection = True
    pl.camera.parallel_scale = 1.15 * radius
    pl.add_text(title, font_size=10, color="black")
    pl.screenshot(str(path_out))
    pl.close()
    return Path(path_out)


def _render_matplotlib(path_in, path_out, solver, title, radius, x_shift=0.0):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio

    m = meshio.read(str(path_in))
    m.points = m.points - np.array([x_shift, 0.0, 0.0])
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    th = np.linspace(0, 2 * math.pi, 300)
    ax.plot(radius * np.cos(th), radius * np.sin(th), "k-", lw=1.5)
    if solver == "mps":
        pts = np.asarray(m.points)
        keep, _ = _mps_points(pts, m.point_data)
        c = (np.asarray(m.point_data["pressure"]).reshape(len(pts), -1)[:, 0][keep]
             if "pressure" in m.point_data else "royalblue")
        ax.scatter(pts[keep, 0], pts[keep, 2], c=c, s=4, cmap="viridis")
    else:
        alpha = None
        for blk, data in zip(m.cells, m.cell_data.get("alpha.water", [])):
            cen = m.points[blk.data].mean(axis=1)
            ax.scatter(cen[:, 0], cen[:, 2], c=np.asarray(data).ravel(), s=3, cmap="Blues", vmin=0, vmax=1)
            alpha = True
        if alpha is None:
            raise KeyError("alpha.water")
    ax.set_aspect("equal")
    ax.set_xlim(-1.1 * radius, 1.1 * radius)
    ax.set_ylim(-1.1 * radius, 1.1 * radius)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    fig.tight_layout()
    fig.savefig(path_out, dpi=100)
    plt.close(fig)
    return Path(path_out)
