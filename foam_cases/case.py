"""Assembling an OpenFOAM case folder from a template and a run configuration.

A case is a copy of ``templates/cylinder_2d`` or ``templates/cylinder_3d`` (package data) plus the
files Python writes: ``system/caseParameters`` (every number, see :func:`parameters`), the mesh
(``tank.msh`` -> ``constant/polyMesh`` by ``gmshToFoam``) and, for a ramped start,
``constant/motion.dat``, the tabulated displacement from ``mps.physics.motion`` so that the MPS
and OpenFOAM runs start the tank the same way.
"""
from __future__ import annotations

import math
import re
import shutil
from importlib import resources
from pathlib import Path

import numpy as np
from sloshcase.motion import from_config as motion_from_config
from sloshcase.rundir import write_json

from . import dictionary, openfoam
from .config import Config
from .mesh import Mesh, write_msh

TEMPLATES = {2: "cylinder_2d", 3: "cylinder_3d"}


def template_dir(dim: int) -> Path:
    return Path(str(resources.files("foam_cases") / "templates" / TEMPLATES[dim]))


def moves(cfg: Config) -> bool:
    """Whether the tank moves at all: a motion table, or a sine of non-zero amplitude."""
    return cfg.motion.kind == "table" or cfg.motion.amplitude > 0


def motion_kind(cfg: Config) -> str:
    """oscillatingLinearMotion for the paper's impulsive, endless sway (phase 0); a table otherwise
    (a ramp, a stop, a phase or a motion table)."""
    m = cfg.motion
    plain = m.kind == "sine" and m.ramp_time == 0 and m.stop_time == 0 and m.phase == 0
    return "oscillatingLinearMotion" if plain else "tabulated6DoFMotion"


def parameters(cfg: Config, mesh: Mesh, *, static: bool, t_end: float, write_interval: float,
               np: int = 1) -> dict:
    """Every number the template dictionaries read (``$name``), with units in the comments."""
    L, h = cfg.tank.length, mesh.cell_size
    R = 0.5 * max(cfg.tank.width, cfg.tank.height) if cfg.tank.shape == "box" else cfg.tank.radius  # half extent
    m, fo = cfg.motion, cfg.foam
    z_w = cfg.z_water
    span = L + 4 * h  # y extent that covers the 2D slab and the 3D tank
    probes = [tuple(p) for p in cfg.probes]
    return {
        "tEnd": t_end,  # s
        "writeDt": write_interval,  # s
        "deltaT0": min(1e-4, fo.max_delta_t),  # s, first time step (the impulsive start needs a small one)
        "maxCo": fo.max_co,
        "maxAlphaCo": fo.max_alpha_co,
        "maxDeltaT": fo.max_delta_t,  # s
        "rhoWater": cfg.fluid.rho,  # kg/m^3
        "nuWater": cfg.fluid.nu,  # m^2/s
        "rhoAir": fo.rho_air,
        "nuAir": fo.nu_air,
        "sigma": fo.sigma,  # N/m
        "gravity": (0.0, 0.0, -cfg.fluid.g),  # m/s^2
        "dynamicFvMesh": "staticFvMesh" if static or not moves(cfg) else "dynamicMotionSolverFvMesh",
        "motionFunction": motion_kind(cfg),
        "swayAmplitude": (m.amplitude, 0.0, 0.0),  # m
        "swayOmega": 2.0 * math.pi * m.frequency,  # rad/s
        "centreOfRotation": centre_of_rotation(cfg),  # m, CofG of tabulated6DoFMotion (the pitch axis)
        "pRefPoint": tuple(mesh.ref_point),  # m
        "hRef": z_w,  # m, constant/hRef: p_rgh = p - rho g (z - hRef) is uniform at rest at any fill
        "fillBoxMin": (-2.0 * R, -span, -2.0 * R),
        "fillBoxMax": (cfg.x_column if cfg.column else 2.0 * R, span, z_w),  # a column: its right edge (a grid line)
        "waterOrigin": (0.0, 0.0, z_w),
        "waterDirection": (0.0, 0.0, 1.0),
        "nProcs": max(1, np),
        # Debian's v1912 ships scotch and metis as dummies: split the box into np slabs, along x
        # in 2D, along the tank axis in 3D (the smaller processor interface: pi R^2 < 2 R L)
        "decompositionMethod": "simple",
        "simpleN": (max(1, np), 1, 1) if cfg.dim == 2 else (1, max(1, np), 1),
        "probesEnabled": bool(probes),
        "probeLocations": probes or [(0.0, 0.0, -R) if cfg.tank.shape == "cylinder" else tuple(mesh.ref_point)],
        # wave gauges: probes of alpha.water at the cell centres of the vertical cell column through each
        # gauge (gauge_columns), kept in their cells as the mesh moves (fixedLocations false)
        "gaugesEnabled": bool(cfg.gauges),
        "gaugeLocations": [tuple(pt) for col in gauge_columns(mesh, cfg.gauges) for pt in col["points"]]
        or [tuple(mesh.ref_point)],
        # surge front ([output].front): alpha.water at the centres of the bottom cell row (front_row)
        "frontEnabled": bool(cfg.front),
        "frontLocations": [tuple(pt) for pt in front_row(mesh)["points"]] if cfg.front else [tuple(mesh.ref_point)],
    }


def front_row(mesh: Mesh) -> dict:
    """The bottom cell row of a 2D box mesh, left to right: ``points`` (cell centres, where the front probes
    sit), ``x_lo``, ``x_hi`` (the cells' x extent) [m] and ``x_wall`` (the left wall's x).  The front
    (foam_cases.results.front_table) is where alpha.water falls through 0.5 along the row."""
    if mesh.kind != "castellated" or mesh.dim != 2:
        raise ValueError("output.front needs the 2D castellated (box) mesh")
    corners = mesh.nodes[mesh.hexes]
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    z0 = lo[:, 2].min()
    idx = np.flatnonzero(np.abs(lo[:, 2] - z0) <= 1e-9 * mesh.cell_size)
    idx = idx[np.argsort(lo[idx, 0])]
    return {"x_wall": float(lo[:, 0].min()), "x_end": float(hi[:, 0].max()),
            "x_lo": [float(v) for v in lo[idx, 0]], "x_hi": [float(v) for v in hi[idx, 0]],
            "points": [tuple(float(c) for c in corners[i].mean(axis=0)) for i in idx]}


def gauge_columns(mesh: Mesh, gauges) -> list[dict]:
    """The cell column of each wave gauge (x_g, y_g) [m] on a castellated mesh: the cells whose x (and,
    in 3D, y) extent holds the gauge, bottom to top.  Each column: ``points`` (their centres, where
    the probes sit), ``dz`` (their heights) and ``z_lo`` (the column's bottom) [m].  The gauge's
    elevation is z_lo + sum(alpha_k dz_k): the liquid height over the gauge, the column integral of
    the volume fraction that OpenFOAM's interfaceHeight function object computes (v1912 does not
    ship it, so foam_cases.results does the sum).  The column is the cells' own: a gauge reads the
    cell column it lies in (on a cell face, the one on its +x side), i.e. at the column centre, within
    h / 2 of the gauge's x."""
    if not gauges:
        return []
    if mesh.kind != "castellated":
        raise ValueError(f"output.gauges need the castellated mesh (cell columns); this mesh is {mesh.kind!r}")
    corners = mesh.nodes[mesh.hexes]
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    cols = []
    for xg, yg in gauges:
        sel = (lo[:, 0] <= xg) & (xg < hi[:, 0])
        if mesh.dim == 3:
            sel &= (lo[:, 1] <= yg) & (yg < hi[:, 1])
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            raise ValueError(f"output.gauges x = {xg:g} m: no cell column of the {mesh.cell_size:g} m mesh there "
                             "(too close to the wall)")
        idx = idx[np.argsort(lo[idx, 2])]
        if mesh.dim == 2:  # one cell across the slab
            idx = idx[np.unique(lo[idx, 2], return_index=True)[1]]
        gap = np.abs(lo[idx[1:], 2] - hi[idx[:-1], 2]).max() if idx.size > 1 else 0.0
        if gap > 1e-9 * mesh.cell_size + 1e-12:
            raise ValueError(f"output.gauges x = {xg:g} m: the cell column there is not contiguous")
        cols.append({"x": float(xg), "y": float(yg), "z_lo": float(lo[idx[0], 2]),
                     "dz": [float(v) for v in hi[idx, 2] - lo[idx, 2]],
                     "points": [tuple(float(c) for c in corners[i].mean(axis=0)) for i in idx]})
    return cols


def centre_of_rotation(cfg: Config) -> tuple:
    """``CofG`` of ``tabulated6DoFMotion`` [m, mesh coordinates]: the pitch axis ``motion.pivot`` = (x_p, z_p)
    at t = 0, as (x_p, 0, z_p).  The mesh's coordinates are the tank coordinates (origin on the cylinder's
    axis, or at the box centre; foam_cases.mesh), so the pivot goes in unchanged.  v1912 places a point
    r0 of the initial mesh at CofG + d(t) + R(angles) (r0 - CofG), d the table's translation (checked by
    tests/foam/test_pitch.py with moveDynamicMesh); without pitch CofG changes nothing."""
    px, pz = (float(v) for v in cfg.motion.pivot)
    return (px, 0.0, pz)


#: Sign of the pitch angle written into tabulated6DoFMotion's (roll pitch yaw) slot relative to
#: sloshcase's pitch (R(theta) = [[cos, sin], [-sin, cos]] on (x, z): a positive pitch lowers the +x end).
#: v1912's quaternion(XYZ, (0, theta, 0)) is the right-handed rotation about +y, the same convention:
#: measured with moveDynamicMesh (tests/foam/test_pitch.py), the angle is written as it is.
PITCH_SIGN = 1.0


def motion_table(cfg: Config, t_end: float) -> str:
    """``tabulated6DoFMotion`` table: ``(t ((x y z) (roll pitch yaw)))``, the displacement
    x(t) - x(0) (and z(t) - z(0) of a table with a z column) and the pitch angle theta(t) [degrees]
    of a table with a pitch column (about ``CofG`` = motion.pivot, :func:`centre_of_rotation`) of the
    one motion object both solvers use (``sloshcase.motion.from_config``: the sine formula, or the
    cubic spline of a motion table).  The tank stands at its t = 0 position when the run starts, as
    in the MPS solver.

    v1912 interpolates the table with a Catmull-Rom spline (interpolateSplineXY); a spacing of
    at most 1 ms and 1/400 of a period keeps the interpolated displacement within ~1e-9 m of the
    formula, so the mesh acceleration (second difference over the solver's step) is not polluted.
    A sine's table outlasts the end time by 0.1 s; a motion table's stops two rows after the end
    time (its spline extrapolated by at most 2 ms when it ends exactly at time.t_end).
    """
    m = cfg.motion
    mo = motion_from_config(m)
    dt = min(1e-3, 1.0 / (400.0 * m.frequency))
    pad = 0.1 if m.kind == "sine" else 2 * dt
    n = math.ceil((t_end + pad) / dt) + 1  # the table must outlast the end time
    z0 = mo.heave(0.0)[0]
    pitched = getattr(mo, "has_pitch", False)
    rows = []
    for i in range(n):
        t = i * dt
        z = f"{mo.heave(t)[0] - z0:.12g}" if mo.has_heave else "0"
        pitch = f"{PITCH_SIGN * math.degrees(mo.pitch(t)[0]):.12g}" if pitched else "0"
        rows.append(f"({t:.9g} (({mo.offset(t):.12g} 0 {z}) (0 {pitch} 0)))")
    return f"{n}\n(\n" + "\n".join(rows) + "\n)\n"


def _motion_words(cfg: Config) -> str:
    m = cfg.motion
    if m.kind == "table":
        return motion_from_config(m).describe()
    words = f"A = {m.amplitude:g} m, f = {m.frequency:g} Hz, ramp = {m.ramp_time:g} s, stop = {m.stop_time:g} s"
    return words + (f", phase = {m.phase:g} rad" if m.phase else "")


def assemble(cfg: Config, mesh: Mesh, dest: Path, params: dict, msh: Path | None = None) -> None:
    """Copy the template to ``dest`` and write caseParameters (+ motion table, + mesh file)."""
    shutil.copytree(template_dir(cfg.dim), dest)
    t = cfg.tank
    size = f"box W = {t.width:g} m, H = {t.height:g} m" if t.shape == "box" else f"R = {t.radius:g} m"
    header = (f"case {cfg.case}: {size}, L = {t.length:g} m, fill = {t.fill:g}, "
              f"{_motion_words(cfg)}\n"
              f"mesh {mesh.kind}, h = {mesh.cell_size:g} m, {mesh.n_cells} cells"
              + (f"\nwater column {cfg.column[0]:g} m x {cfg.column[1]:g} m at the left wall" if cfg.column else ""))
    (dest / "system" / "caseParameters").write_text(dictionary.write_parameters(params, header))
    cols = gauge_columns(mesh, cfg.gauges)
    if cols:  # what foam_cases.results.gauges_table needs to turn the probes into elevations
        write_json(dest / "gauges.json", {"note": "wave gauges: z = z_lo + sum(alpha_k dz_k) over each column's probes, "
                                                  "in the order of system/controlDict's gauges probes", "columns": cols})
    if cfg.front:  # what foam_cases.results.front_table needs to turn the probes into the front
        row = front_row(mesh)
        write_json(dest / "front.json", {"note": "surge front: alpha.water probes at the bottom cell row's centres, "
                                                 "left to right (system/controlDict's front probes)",
                                         **{k: v for k, v in row.items() if k != "points"}})
    if params["motionFunction"] == "tabulated6DoFMotion":
        (dest / "constant" / "motion.dat").write_text(motion_table(cfg, params["tEnd"]))
    if msh is not None:
        shutil.copy(msh, dest / "tank.msh")


def retype_patches(boundary: Path, types: dict) -> None:
    """Set ``type`` (and ``physicalType``) of the named patches in ``constant/polyMesh/boundary``."""
    text = boundary.read_text()
    for name, typ in types.items():
        pat = re.compile(r"(\n\s*" + re.escape(name) + r"\s*\{)([^}]*)(\})")
        m = pat.search(text)
        if m is None:
            raise openfoam.FoamError(f"{boundary}: patch '{name}' not found after gmshToFoam")
        body = re.sub(r"(\btype\s+)\w+;", rf"\g<1>{typ};", m.group(2))
        body = re.sub(r"(\bphysicalType\s+)\w+;", rf"\g<1>{typ};", body)
        text = text[:m.start(2)] + body + text[m.end(2):]
    boundary.write_text(text)


def make_mesh(case: Path, mesh: Mesh) -> None:
    """MSH 2.2 -> polyMesh (gmshToFoam), patch types (wall, empty), checkMesh."""
    write_msh(mesh, case / "tank.msh")
    openfoam.run(["gmshToFoam", "tank.msh"], case, "gmshToFoam")
    types = {"walls": "wall"}
    if mesh.dim == 2:
        types.update(front="empty", back="empty")
    retype_patches(case / "constant" / "polyMesh" / "boundary", types)
    openfoam.run(["checkMesh"], case, "checkMesh")
    log = (case / "log.checkMesh").read_text(errors="replace")
    if "Mesh OK." not in log:
        raise openfoam.FoamError(f"checkMesh did not pass; log {case / 'log.checkMesh'}:\n" + openfoam.tail(case / "log.checkMesh"))


def fill(case: Path, mesh: Mesh) -> None:
    """Initial liquid: setFields (castellated: faces on the water line) or setAlphaField (plane cut)."""
    if mesh.kind == "castellated":
        openfoam.run(["setFields"], case, "setFields")
    else:
        openfoam.run(["setAlphaField"], case, "setAlphaField")


def copy_mesh(src: Path, dest: Path) -> None:
    shutil.copytree(src / "constant" / "polyMesh", dest / "constant" / "polyMesh")
