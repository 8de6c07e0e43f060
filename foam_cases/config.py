"""Run configuration of the OpenFOAM reference cases: load, merge, validate, write.

The configuration is the project's shared TOML document (``data/case_paper.toml``): the sections
``[tank]``, ``[motion]``, ``[fluid]`` and ``[time]`` mean the same thing to the MPS solver and to
OpenFOAM; ``[foam]`` holds the keys only this package reads (mesh kind, resolution preset, Courant
limits, processes, air and surface tension).  Sections that belong to the MPS side (``[mps]``,
``[output]``, ``[initial]``) are accepted: ``[output].probes`` becomes wall-pressure probes, and
``[initial].kind`` must be ``"fill"`` (still liquid), the only start OpenFOAM cases here support.

Values are data, never code: every number is checked to be finite and in range, every word to be
one of a known set, and every error is a :class:`ConfigError` whose one-line message names the
key, the value and what is allowed.  Nothing here touches the disk except :func:`read_toml`.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """Bad configuration: the message names the key, the value and what is allowed."""


# --------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class Tank:
    shape: str = "cylinder"  # "cylinder" (axis along y); "box" is an MPS-only shape for now
    radius: float = 0.235  # m, cylinder radius (D = 0.47 m)
    length: float = 0.94  # m, extent along y; a 2D result is per metre times this length
    width: float = 1.0  # m, box only (not used here)
    height: float = 0.5  # m, box only (not used here)
    fill: float = 0.5  # -, liquid depth / diameter, in (0, 1)


@dataclass(frozen=True)
class Motion:
    amplitude: float = 0.015  # m, sway amplitude A of x(t) = A r(t) sin(2 pi f t)
    frequency: float = 1.2  # Hz, f
    ramp_time: float = 0.0  # s, 0 = impulsive start (paper eq. 9); > 0: r(t) = (1 - cos(pi t/T))/2
    stop_time: float = 0.0  # s, 0 = sway forever; > 0: the tank stops at its first crest after this time
    #                         (velocity zero there) and stays put: a free-decay run (natural frequency)


@dataclass(frozen=True)
class Fluid:
    rho: float = 1000.0  # kg/m^3, liquid (water) density
    nu: float = 1.0e-6  # m^2/s, liquid kinematic viscosity
    g: float = 9.81  # m/s^2, gravity magnitude, acting along -z


@dataclass(frozen=True)
class Time:
    t_end: float = 10.0  # s, simulated time
    output_interval: float = 0.05  # s, snapshot (field write) interval; 0 = only the end time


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
    ("tank", "shape"): ("cylinder",),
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
}


@dataclass(frozen=True)
class Config:
    case: str
    tank: Tank
    motion: Motion
    fluid: Fluid
    time: Time
    foam: Foam
    probes: tuple = field(default_factory=tuple)  # ((x, y, z), ...) m, from [output].probes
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
        w = self.foam.write_interval if self.foam.write_interval > 0 else self.time.output_interval
        return w if w > 0 else self.time.t_end

    @property
    def z_water(self) -> float:
        """Still-water level [m] (origin on the tank axis): -R + fill * 2R."""
        return self.tank.radius * (2.0 * self.tank.fill - 1.0)

    @property
    def liquid_area(self) -> float:
        """Exact liquid cross-section area [m^2] of a circle of radius R filled to depth fill * 2R."""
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
def _coerce(section: str, key: str, value: Any, default: Any) -> Any:
    where = f"{section}.{key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r}: expected a finite number")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
        return value
    raise TypeError(where)


def merge(base: dict, update: dict) -> dict:
    """Recursive dict merge (``update`` wins); neither input is modified."""
    out = copy.deepcopy(base)
    for k, v in update.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def from_dict(d: dict) -> Config:
    """Build and validate a :class:`Config` from a (merged) dictionary."""
    valid_top = ["case", *SECTIONS, *FOREIGN_SECTIONS]
    for key in d:
        if key not in valid_top:
            raise ConfigError(f"unknown section or top-level key '{key}'; valid: {', '.join(valid_top)}")
    case = d.get("case", "cylinder_sway")
    if case not in CASES:
        raise ConfigError(f"case = {case!r}; allowed: {', '.join(CASES)}")
    built = {}
    for name, cls in SECTIONS.items():
        raw = d.get(name, {})
        if not isinstance(raw, dict):
            raise ConfigError(f"[{name}] must be a table of key = value pairs")
        valid = [f.name for f in fields(cls)]
        for key in raw:
            if key not in valid:
                raise ConfigError(f"unknown key '{name}.{key}'; valid keys of [{name}]: {', '.join(valid)}")
        defaults = cls()
        built[name] = cls(**{k: _coerce(name, k, v, getattr(defaults, k)) for k, v in raw.items()})
    foreign = {}
    for name in FOREIGN_SECTIONS:
        if name in d:
            if not isinstance(d[name], dict):
                raise ConfigError(f"[{name}] must be a table of key = value pairs")
            foreign[name] = copy.deepcopy(d[name])
    kind = foreign.get("initial", {}).get("kind", "fill")
    if kind != "fill":
        raise ConfigError(f"initial.kind = {kind!r}; allowed in foam_cases: fill (still liquid at the fill level)")
    probes = _probes(foreign.get("output", {}).get("probes", []))
    if not CASES[case].moving and built["motion"].amplitude != 0.0:
        built["motion"] = dataclasses.replace(built["motion"], amplitude=0.0)
    cfg = Config(case=case, probes=probes, foreign=foreign, **built)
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


def _range(cond: bool, key: str, value: Any, allowed: str) -> None:
    if not cond:
        raise ConfigError(f"{key} = {value!r} is out of range; allowed: {allowed}")


def validate(cfg: Config) -> None:
    """Range checks; raises :class:`ConfigError` naming the first offending key."""
    for (sec, key), allowed in CHOICES.items():
        v = getattr(getattr(cfg, sec), key)
        if v not in allowed:
            raise ConfigError(f"{sec}.{key} = {v!r}; allowed: {', '.join(map(str, allowed))}")
    t, m, fl, tm, fo = cfg.tank, cfg.motion, cfg.fluid, cfg.time, cfg.foam
    _range(0 < t.radius <= 100, "tank.radius", t.radius, "0 < radius <= 100 m")
    _range(0 < t.length <= 1000, "tank.length", t.length, "0 < length <= 1000 m")
    _range(t.width > 0, "tank.width", t.width, "> 0 m")
    _range(t.height > 0, "tank.height", t.height, "> 0 m")
    _range(0.0 < t.fill < 1.0, "tank.fill", t.fill, "0 < fill < 1 (liquid depth / diameter)")
    _range(0 <= m.amplitude < t.radius, "motion.amplitude", m.amplitude, f"0 <= A < tank.radius = {t.radius:g} m")
    _range(0 < m.frequency <= 100, "motion.frequency", m.frequency, "0 < f <= 100 Hz")
    _range(0 <= m.ramp_time <= tm.t_end, "motion.ramp_time", m.ramp_time, f"0 <= ramp_time <= time.t_end = {tm.t_end:g} s")
    _range(m.stop_time == 0 or m.stop_time >= m.ramp_time, "motion.stop_time", m.stop_time,
           f"0 (never) or >= motion.ramp_time = {m.ramp_time:g} s")
    _range(0 < fl.rho <= 1e5, "fluid.rho", fl.rho, "0 < rho <= 1e5 kg/m^3")
    _range(0 < fl.nu <= 1, "fluid.nu", fl.nu, "0 < nu <= 1 m^2/s")
    _range(0 <= fl.g <= 100, "fluid.g", fl.g, "0 <= g <= 100 m/s^2")
    _range(0 < tm.t_end <= 1e5, "time.t_end", tm.t_end, "0 < t_end <= 1e5 s")
    _range(0 <= tm.output_interval <= tm.t_end, "time.output_interval", tm.output_interval,
           f"0 <= output_interval <= time.t_end = {tm.t_end:g} s (0 = end time only)")
    h_max = 2 * t.radius / 8
    _range(fo.cell_size == 0 or 0 < fo.cell_size <= h_max, "foam.cell_size", fo.cell_size,
           f"0 (use foam.res) or 0 < h <= {h_max:g} m (at least 8 cells across the diameter)")
    _range(cfg.cell_size >= 2 * t.radius / 4000, "foam.cell_size", cfg.cell_size,
           f">= {2 * t.radius / 4000:g} m (at most 4000 cells across the diameter)")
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
    for p in cfg.probes:
        x, y, z = p
        inside = math.hypot(x, z) <= t.radius * (1 + 1e-9) and (cfg.dim == 2 or abs(y) <= t.length / 2)
        if not inside:
            raise ConfigError(f"output.probes point {list(p)} is outside the tank; allowed: "
                              f"sqrt(x^2 + z^2) <= {t.radius:g} m" + ("" if cfg.dim == 2 else f", |y| <= {t.length / 2:g} m"))


# --------------------------------------------------------------------------- reading / writing
def read_toml(path: str | Path) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"cannot read configuration file {str(path)!r}: {e.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None


def load(path: str | Path | None = None, overrides: dict | None = None) -> Config:
    """Defaults (the paper's case) <- the TOML file at ``path`` <- ``overrides`` (nested dict)."""
    d: dict = {}
    if path is not None:
        d = read_toml(path)
    if overrides:
        d = merge(d, overrides)
    return from_dict(d)


def to_toml(d: dict) -> str:
    """Write a configuration dictionary as TOML (tables of scalars and lists of scalars/lists)."""

    def val(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        raise TypeError(f"cannot write {v!r} as TOML")

    lines = [f"{k} = {val(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {val(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"
