"""Run configuration of the OpenFOAM reference cases: load, merge, validate, write.

The configuration is the project's shared TOML document (``data/case_paper.toml``): the sections
``[tank]``, ``[motion]``, ``[fluid]`` and ``[time]`` mean the same thing to the MPS solver and to
OpenFOAM; ``[foam]`` holds the keys only this package reads (mesh kind, resolution preset, Courant
limits, processes, air and surface tension).  Sections that belong to the MPS side (``[mps]``,
``[output]``, ``[initial]``) are accepted: ``[output].probes`` becomes wall-pressure probes, ``[output].gauges`` wave gauges, and
``[initial].kind`` must be ``"fill"`` (still liquid) or, for the dam-break case, ``"column"`` (a water column
``initial.column_width`` x ``initial.column_height`` against the left wall, x = -W/2); ``[output].front`` writes
the dam break's surge front (``front.csv``).

Values are data, never code: every number is checked to be finite and in range, every word to be
one of a known set, and every error is a :class:`ConfigError` whose one-line message names the
key, the value and what is allowed.  Nothing here touches the disk except :func:`read_toml`.
"""
from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sloshcase.config import (CaseConfig, ConfigError, Fluid, Motion, Tank, Time, build_section, check, check_choices, merge,
                              gauge_points, read_toml, resolve_paths, to_toml, validate_shared)


ROOT = Path(__file__).resolve().parents[1]
#: Akyildiz & Unal 2006 pitch case: the motion table (theta = 4 deg sin 2t, the MPS case akyildiz_2006's) and the
#: transducers 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, 0.45 m), tank coordinates [m]
AKYILDIZ_MOTION = str(ROOT / "data" / "akyildiz_unal2006_pitch_motion.csv")
AKYILDIZ_PROBES = [[0.46, 0.0, -0.31 + 0.17], [-0.46, 0.0, -0.31 + 0.45]]

# [tank], [motion], [fluid], [time]: the shared sections and their one set of ranges (sloshcase),
# read the same way by the MPS solver.  "box" tanks: the 2D box cases only (validate checks the case's shape).
@dataclass(frozen=True)
class Foam:
    mesh: str = "castellated"  # "castellated" (stair-step Cartesian, stable on v1912) | "ogrid"
    res: str = "coarse"  # resolution preset: "coarse" | "medium" | "fine" (cell sizes: PRESETS)
    cell_size: float = 0.0  # m, overrides the preset when > 0
    max_co: float = 0.5  # -, maxCo of the adaptive time step
    max_alpha_co: float = 0.5  # -, maxAlphaCo (interface Courant number)
    max_delta_t: float = 0.005  # s, maxDeltaT
    np: int = 1  # MPI processes; > 1: decomposePar + mpirun -np N interFoam -parallel
    write_interval: float = 0.0  # s, field write interval; 0 = time.output_interval
    rho_air: float = 1.0  # kg/m^3
    nu_air: float = 1.48e-5  # m^2/s
    sigma: float = 0.07  # N/m, surface tension water-air
    smoke_test: bool = True  # run the at-rest smoke test on the mesh before the production run
    smoke_t_end: float = 0.5  # s, length of the smoke test
    smoke_max_co: float = 1.0e-6  # -, the smoke test fails when max Courant reaches this
    vtk: bool = True  # foamToVTK snapshots of alpha.water (and p, U) after the run


#: Cell sizes [m] of the resolution presets, by case dimension.
PRESETS = {
    2: {"coarse": 0.010, "medium": 0.005, "fine": 0.0025},
    3: {"coarse": 0.020, "medium": 0.010, "fine": 0.005},
}

SECTIONS = {"tank": Tank, "motion": Motion, "fluid": Fluid, "time": Time, "foam": Foam}
#: Sections other solvers own; accepted and (except for what the module docstring says) ignored.
FOREIGN_SECTIONS = ("mps", "output", "initial")
CHOICES = {
    ("tank", "shape"): ("cylinder", "box"),
    ("foam", "mesh"): ("castellated", "ogrid"),
    ("foam", "res"): ("coarse", "medium", "fine"),
}


@dataclass(frozen=True)
class CaseSpec:
    """A registered case: its name, dimension, whether the tank moves, and what it is for."""

    name: str
    dim: int  # 2 (x-z slab, one cell thick) | 3
    moving: bool  # False: static mesh, motion.amplitude forced to 0
    doc: str
    defaults: dict = field(default_factory=dict)  # merged under the user's configuration (e.g. a box [tank])
    shape: str = "cylinder"  # the tank.shape this case needs
    initial_kinds: tuple = ("fill",)  # the [initial].kind values this case accepts


CASES = {
    "cylinder_sway": CaseSpec(
        "cylinder_sway", 3, True,
        "3D horizontal cylinder (R, L from [tank]), swayed along x; forces of the whole tank."),
    "cylinder_sway_2d": CaseSpec(
        "cylinder_sway_2d", 2, True,
        "2D x-z cross-section, one cell thick, swayed along x; forces scaled by L / thickness."),
    "hydrostatic_cylinder_2d": CaseSpec(
        "hydrostatic_cylinder_2d", 2, False,
        "2D cross-section at rest (static mesh): Fz must equal -(liquid weight), Fx = 0."),
    "box_sway_2d": CaseSpec(
        "box_sway_2d", 2, True,
        "2D rectangular tank (the MPS box_sway: width 1 m, height 0.6 m, half full), swayed along x. "
        "Linear theory: omega_1^2 = g k tanh(k h), k = pi / width (0.758 Hz).",
        defaults={"tank": {"shape": "box", "width": 1.0, "height": 0.6, "length": 0.1, "fill": 0.5},
                  "motion": {"amplitude": 0.01, "frequency": 0.7}},
        shape="box"),
    "faltinsen_2000_2d": CaseSpec(
        "faltinsen_2000_2d", 2, True,
        "Faltinsen et al. 2000 (J. Fluid Mech. 407, Fig. 7): tank breadth 1.73 m, water depth 0.6 m, tank "
        "height 1.15 m, sway x = A sin(2 pi t / T + pi / 2) (from rest at a crest, as PySPH's example that uses "
        "the same data), A = 0.032 m, T = 1.3 s; wave gauges 0.05 m from the left (z_0, the data's) and "
        "right wall (data/faltinsen2000_sway_wave.csv).",
        defaults={"tank": {"shape": "box", "width": 1.73, "height": 1.15, "length": 0.1, "fill": 0.6 / 1.15},
                  "motion": {"amplitude": 0.032, "frequency": 1.0 / 1.3, "phase": 0.5 * math.pi},
                  "output": {"gauges": [[-1.73 / 2 + 0.05], [1.73 / 2 - 0.05]]}},
        shape="box"),
    "dam_break_2d": CaseSpec(
        "dam_break_2d", 2, False,
        "Dam break of Martin & Moyce 1952 / Koshizuka & Oka 1996 (the MPS dam_break): a water column a = 0.146 m "
        "wide, 2a high against the left wall of a box 4a = 0.584 m wide, 0.35 m high, released at t = 0; the "
        "surge front (front.csv, distance from the left wall) against data/martin_moyce1952_dambreak_front.csv. "
        "The mesh has grid lines on the column's edge and top (exact initial volume); no at-rest smoke test "
        "(the liquid is not at rest).",
        defaults={"tank": {"shape": "box", "width": 0.584, "height": 0.35, "length": 0.1, "fill": 0.5},
                  "initial": {"kind": "column", "column_width": 0.146, "column_height": 0.292},
                  "output": {"front": True}, "time": {"t_end": 0.4, "output_interval": 0.02},
                  "foam": {"smoke_test": False}},
        shape="box", initial_kinds=("column",)),
    "akyildiz_2006_2d": CaseSpec(
        "akyildiz_2006_2d", 2, True,
        "Akyildiz & Unal 2006 (Ocean Eng. 33:2135, Fig. 5), the MPS akyildiz_2006's 2D section: box 0.92 m (x) x "
        "0.62 m, 0.46 m wide (y, the force's scale), 75 % full, pitched theta = 4 deg sin(2 t) about motion.pivot = "
        "the floor centre (0, -0.31) (motion table data/akyildiz_unal2006_pitch_motion.csv; tabulated6DoFMotion about "
        "CofG = the pivot); wall pressure probes at transducers 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, "
        "0.45 m) -> probes.csv, against data/akyildiz_unal2006_pitch_pressure.csv.",
        defaults={"tank": {"shape": "box", "width": 0.92, "height": 0.62, "length": 0.46, "fill": 0.75},
                  "motion": {"kind": "table", "table": AKYILDIZ_MOTION, "amplitude": 0.0, "frequency": 1.0 / math.pi,
                             "pivot": [0.0, -0.31]},
                  "output": {"probes": AKYILDIZ_PROBES}, "time": {"t_end": 10.0, "output_interval": 0.1},
                  # air 100x as viscous as real air (nu 1e-3 m^2/s): the pitched (gravity-oblique) grid drives spurious air
                  # currents above the interface that grow until interFoam v1912 stops (SIGFPE); see foam_cases/README.md
                  "foam": {"nu_air": 1.0e-3}},
        shape="box"),
}


@dataclass(frozen=True)
class Config(CaseConfig):  # case, tank, motion, fluid, time (sloshcase), then the OpenFOAM section
    foam: Foam
    probes: tuple = field(default_factory=tuple)  # ((x, y, z), ...) m, from [output].probes
    gauges: tuple = field(default_factory=tuple)  # ((x, y), ...) m, wave gauges from [output].gauges (tank coordinates)
    column: tuple = ()  # (width, height) m of the initial water column at the left wall ([initial].kind = "column")
    front: bool = False  # [output].front: the surge front along the floor -> front.csv
    foreign: dict = field(default_factory=dict)  # other solvers' sections, kept for config.toml

    @property
    def spec(self) -> CaseSpec:
        return CASES[self.case]

    @property
    def dim(self) -> int:
        return self.spec.dim

    @property
    def cell_size(self) -> float:
        """Cell size h [m]: ``foam.cell_size`` if set, else the preset of this dimension."""
        return self.foam.cell_size if self.foam.cell_size > 0 else PRESETS[self.dim][self.foam.res]

    @property
    def write_interval(self) -> float:
        """Field write interval [s]: foam.write_interval, else time.output_interval, at most (and when
        0) time.t_end -- the end time is always written."""
        w = self.foam.write_interval if self.foam.write_interval > 0 else self.time.output_interval
        return min(w, self.time.t_end) if w > 0 else self.time.t_end

    @property
    def z_water(self) -> float:
        """Still-water level [m] (origin on the tank axis, or the box centre): -R + fill * 2R, -H/2 + fill H;
        with a water column, the column's top -H/2 + column height."""
        if self.column:
            return -0.5 * self.tank.height + self.column[1]
        if self.tank.shape == "box":
            return self.tank.height * (self.tank.fill - 0.5)
        return self.tank.radius * (2.0 * self.tank.fill - 1.0)

    @property
    def x_column(self) -> float | None:
        """x [m] of the water column's right edge (tank coordinates), None without a column."""
        return -0.5 * self.tank.width + self.column[0] if self.column else None

    @property
    def span(self) -> float:
        """The smallest extent of the cross-section [m]: the diameter, or min(width, height) of a box."""
        return min(self.tank.width, self.tank.height) if self.tank.shape == "box" else 2.0 * self.tank.radius

    @property
    def liquid_area(self) -> float:
        """Exact liquid cross-section area [m^2] of a circle of radius R filled to depth fill * 2R (a box:
        width x depth; a water column: its width x height)."""
        if self.column:
            return self.column[0] * self.column[1]
        if self.tank.shape == "box":
            return self.tank.width * self.tank.depth
        R, fill = self.tank.radius, self.tank.fill
        theta = 2.0 * math.acos(1.0 - 2.0 * fill)  # central angle of the wetted segment
        return 0.5 * R * R * (theta - math.sin(theta))

    @property
    def liquid_weight(self) -> float:
        """Exact weight [N] of the liquid of the whole tank: rho g A L."""
        return self.fluid.rho * self.fluid.g * self.liquid_area * self.tank.length

    def to_dict(self) -> dict:
        d: dict = {"case": self.case}
        for name in SECTIONS:
            d[name] = dataclasses.asdict(getattr(self, name))
        for name, sec in self.foreign.items():
            d[name] = copy.deepcopy(sec)
        return d


# --------------------------------------------------------------------------- building
def from_dict(d: dict) -> Config:
    """Build and validate a :class:`Config` from a (merged) dictionary."""
    valid_top = ["case", *SECTIONS, *FOREIGN_SECTIONS]
    for key in d:
        if key not in valid_top:
            raise ConfigError(f"unknown section or top-level key '{key}'; valid: {', '.join(valid_top)}")
    case = d.get("case", "cylinder_sway")
    if case not in CASES:
        raise ConfigError(f"case = {case!r}; allowed: {', '.join(CASES)}")
    d = merge(copy.deepcopy(CASES[case].defaults), d)
    built = {}
    for name, cls in SECTIONS.items():
        built[name] = build_section(name, cls, d.get(name, {}))
    foreign = {}
    for name in FOREIGN_SECTIONS:
        if name in d:
            if not isinstance(d[name], dict):
                raise ConfigError(f"[{name}] must be a table of key = value pairs")
            foreign[name] = copy.deepcopy(d[name])
    ini = foreign.get("initial", {})
    kind = ini.get("kind", "fill")
    kinds = CASES[case].initial_kinds
    if kind not in kinds:
        words = {"fill": "fill (still liquid at the fill level)", "column": "column (a water column at the left wall)"}
        raise ConfigError(f"initial.kind = {kind!r}; allowed for case {case}: " + ", ".join(words[k] for k in kinds))
    column = ()
    if kind == "column":
        tk = built["tank"]
        cw, ch = ini.get("column_width", 0.0), ini.get("column_height", 0.0)
        for key, v, top in (("initial.column_width", cw, tk.width), ("initial.column_height", ch, tk.height)):
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and 0 < v < top
            check(ok, key, v, f"0 < value < {top:g} m (the tank's extent)")
        column = (float(cw), float(ch))
    front = foreign.get("output", {}).get("front", False)
    check(isinstance(front, bool), "output.front", front, "true or false")
    check(not front or built["tank"].shape == "box", "output.front", front, "false unless tank.shape = 'box'")
    probes = _probes(foreign.get("output", {}).get("probes", []))
    if not CASES[case].moving and (built["motion"].amplitude != 0.0 or built["motion"].kind != "sine"):
        built["motion"] = dataclasses.replace(built["motion"], kind="sine", table="", amplitude=0.0)
    gauges = gauge_points(foreign.get("output", {}).get("gauges", []), built["tank"], CASES[case].dim)
    cfg = Config(case=case, probes=probes, gauges=gauges, column=column, front=front, foreign=foreign, **built)
    validate(cfg)
    return cfg


def _probes(raw: Any) -> tuple:
    if not isinstance(raw, list):
        raise ConfigError(f"output.probes = {raw!r}: expected a list of [x, y, z] points in metres")
    out = []
    for p in raw:
        ok = isinstance(p, list) and len(p) == 3 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in p)
        if not ok:
            raise ConfigError(f"output.probes entry {p!r}: expected [x, y, z] in metres")
        out.append(tuple(float(c) for c in p))
    return tuple(out)


_range = check


def validate(cfg: Config) -> None:
    """Range checks; raises :class:`ConfigError` naming the first offending key."""
    check_choices(cfg, CHOICES)  # first: "box" is refused by name before the shared ranges
    validate_shared(cfg)  # [tank], [motion], [fluid], [time]: the ranges both solvers share
    t, tm, fl, fo = cfg.tank, cfg.time, cfg.fluid, cfg.foam
    _range(t.shape == cfg.spec.shape, "tank.shape", t.shape, f"'{cfg.spec.shape}' for case {cfg.case}")
    _range(t.shape != "box" or fo.mesh == "castellated", "foam.mesh", fo.mesh, "'castellated' for a box tank")
    h_max = cfg.span / 8
    _range(fo.cell_size == 0 or 0 < fo.cell_size <= h_max, "foam.cell_size", fo.cell_size,
           f"0 (use foam.res) or 0 < h <= {h_max:g} m (at least 8 cells across the tank)")
    _range(cfg.cell_size >= cfg.span / 4000, "foam.cell_size", cfg.cell_size,
           f">= {cfg.span / 4000:g} m (at most 4000 cells across the tank)")
    _range(0 < fo.max_co <= 0.5, "foam.max_co", fo.max_co, "0 < maxCo <= 0.5")
    _range(0 < fo.max_alpha_co <= 0.5, "foam.max_alpha_co", fo.max_alpha_co, "0 < maxAlphaCo <= 0.5")
    _range(0 < fo.max_delta_t <= 0.1, "foam.max_delta_t", fo.max_delta_t, "0 < maxDeltaT <= 0.1 s")
    _range(1 <= fo.np <= 4096, "foam.np", fo.np, "1 <= np <= 4096")
    _range(0 <= fo.write_interval <= tm.t_end, "foam.write_interval", fo.write_interval,
           f"0 (use time.output_interval) or 0 < w <= time.t_end = {tm.t_end:g} s")
    _range(0 < fo.rho_air < fl.rho, "foam.rho_air", fo.rho_air, f"0 < rho_air < fluid.rho = {fl.rho:g} kg/m^3")
    _range(0 < fo.nu_air <= 1, "foam.nu_air", fo.nu_air, "0 < nu_air <= 1 m^2/s")
    _range(0 <= fo.sigma <= 10, "foam.sigma", fo.sigma, "0 <= sigma <= 10 N/m")
    _range(0 < fo.smoke_t_end <= 10, "foam.smoke_t_end", fo.smoke_t_end, "0 < smoke_t_end <= 10 s")
    _range(0 < fo.smoke_max_co <= 1e-3, "foam.smoke_max_co", fo.smoke_max_co, "0 < smoke_max_co <= 1e-3")
    _range(not cfg.gauges or fo.mesh == "castellated", "foam.mesh", fo.mesh,
           "'castellated' with output.gauges (a gauge sums alpha over a vertical cell column)")
    for p in cfg.probes:
        x, y, z = p
        if t.shape == "box":
            inside = abs(x) <= t.width / 2 * (1 + 1e-9) and abs(z) <= t.height / 2 * (1 + 1e-9)
            where = f"|x| <= {t.width / 2:g} m, |z| <= {t.height / 2:g} m"
        else:
            inside = math.hypot(x, z) <= t.radius * (1 + 1e-9)
            where = f"sqrt(x^2 + z^2) <= {t.radius:g} m"
        inside = inside and (cfg.dim == 2 or abs(y) <= t.length / 2)
        if not inside:
            raise ConfigError(f"output.probes point {list(p)} is outside the tank; allowed: "
                              + where + ("" if cfg.dim == 2 else f", |y| <= {t.length / 2:g} m"))


# --------------------------------------------------------------------------- reading
def load(path: str | Path | None = None, overrides: dict | None = None) -> Config:
    """Defaults (the paper's case) <- the TOML file at ``path`` <- ``overrides`` (nested dict)."""
    d: dict = {}
    if path is not None:
        d = resolve_paths(read_toml(path), Path(path).parent)  # motion.table: relative to the case file
    if overrides:
        d = merge(d, resolve_paths(overrides, Path.cwd()))
    return from_dict(d)


__all__ = ["Config", "ConfigError", "CASES", "PRESETS", "SECTIONS", "Tank", "Motion", "Fluid", "Time", "Foam",
           "from_dict", "load", "merge", "read_toml", "to_toml", "validate"]
