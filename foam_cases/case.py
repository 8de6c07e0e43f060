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

from sloshcase.motion import sway_displacement

from . import dictionary, openfoam
from .config import Config
from .mesh import Mesh, write_msh

TEMPLATES = {2: "cylinder_2d", 3: "cylinder_3d"}


def template_dir(dim: int) -> Path:
    return Path(str(resources.files("foam_cases") / "templates" / TEMPLATES[dim]))


def motion_kind(cfg: Config) -> str:
    """oscillatingLinearMotion for the paper's impulsive, endless sway; a table otherwise."""
    plain = cfg.motion.ramp_time == 0 and cfg.motion.stop_time == 0
    return "oscillatingLinearMotion" if plain else "tabulated6DoFMotion"


def parameters(cfg: Config, mesh: Mesh, *, static: bool, t_end: float, write_interval: float,
               np: int = 1) -> dict:
    """Every number the template dictionaries read (``$name``), with units in the comments."""
    R, L, h = cfg.tank.radius, cfg.tank.length, mesh.cell_size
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
        "dynamicFvMesh": "staticFvMesh" if static or m.amplitude == 0 else "dynamicMotionSolverFvMesh",
        "motionFunction": motion_kind(cfg),
        "swayAmplitude": (m.amplitude, 0.0, 0.0),  # m
        "swayOmega": 2.0 * math.pi * m.frequency,  # rad/s
        "pRefPoint": tuple(mesh.ref_point),  # m
        "fillBoxMin": (-2.0 * R, -span, -2.0 * R),
        "fillBoxMax": (2.0 * R, span, z_w),
        "waterOrigin": (0.0, 0.0, z_w),
        "waterDirection": (0.0, 0.0, 1.0),
        "nProcs": max(1, np),
        # Debian's v1912 ships scotch and metis as dummies: split the box into np slabs, along x
        # in 2D, along the tank axis in 3D (the smaller processor interface: pi R^2 < 2 R L)
        "decompositionMethod": "simple",
        "simpleN": (max(1, np), 1, 1) if cfg.dim == 2 else (1, max(1, np), 1),
        "probesEnabled": bool(probes),
        "probeLocations": probes or [(0.0, 0.0, -R)],
    }


def motion_table(cfg: Config, t_end: float) -> str:
    """``tabulated6DoFMotion`` table: ``(t ((x y z) (roll pitch yaw)))``, x from sway_displacement.

    v1912 interpolates the table with a Catmull-Rom spline (interpolateSplineXY); a spacing of
    at most 1 ms and 1/400 of a period keeps the interpolated displacement within ~1e-9 m of the
    formula, so the mesh acceleration (second difference over the solver's step) is not polluted.
    """
    m = cfg.motion
    dt = min(1e-3, 1.0 / (400.0 * m.frequency))
    n = math.ceil((t_end + 0.1) / dt) + 1  # the table must outlast the end time
    rows = [f"({i * dt:.9g} (({sway_displacement(i * dt, m.amplitude, m.frequency, m.ramp_time, m.stop_time):.12g} 0 0) (0 0 0)))"
            for i in range(n)]
    return f"{n}\n(\n" + "\n".join(rows) + "\n)\n"


def assemble(cfg: Config, mesh: Mesh, dest: Path, params: dict, msh: Path | None = None) -> None:
    """Copy the template to ``dest`` and write caseParameters (+ motion table, + mesh file)."""
    shutil.copytree(template_dir(cfg.dim), dest)
    header = (f"case {cfg.case}: R = {cfg.tank.radius:g} m, L = {cfg.tank.length:g} m, fill = {cfg.tank.fill:g}, "
              f"A = {cfg.motion.amplitude:g} m, f = {cfg.motion.frequency:g} Hz, ramp = {cfg.motion.ramp_time:g} s, stop = {cfg.motion.stop_time:g} s\n"
              f"mesh {mesh.kind}, h = {mesh.cell_size:g} m, {mesh.n_cells} cells")
    (dest / "system" / "caseParameters").write_text(dictionary.write_parameters(params, header))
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
