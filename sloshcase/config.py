"""The shared sections of a case file, validated once for both solvers and the judge.

A case is a TOML document (``data/case_paper.toml`` documents every key).  Its sections
``[tank]``, ``[motion]``, ``[fluid]`` and ``[time]`` mean the same thing to the MPS solver and to
OpenFOAM and are defined here, with one set of ranges; each solver adds its own sections
(``[mps]``, ``[initial]``, ``[output]``; ``[foam]``) and its own checks on top.

Values are data, never code: every number is checked to be finite and in range, every word to be
one of a known set, unknown keys are rejected by name, and every error is a :class:`ConfigError`
whose one-line message names the key, the value and what is allowed.

The ranges where the two solvers used to differ, and the choice made:

* ``fluid.nu``: ``0 <= nu <= 1 m^2/s``.  0 (inviscid) stays allowed: linear potential theory is
  inviscid and the MPS runs it; the upper bound is OpenFOAM's former one (a sanity bound).
* ``motion.amplitude``: ``0 <= A <`` half the tank's extent along the sway axis (the cylinder's
  radius, the box's width / 2).  A sway of the tank's own size is not a sloshing case this suite
  validates (linear theory, the paper: A / R = 0.064); OpenFOAM refused it already.
* ``motion.ramp_time <= time.t_end``: a ramp longer than the run is a mistake in the input (the tank
  would never reach its amplitude; OpenFOAM refused it already).
* ``time.output_interval >= 0`` only: a run shorter than its snapshot interval is a smoke run, not a
  mistake (the OpenFOAM side writes its fields at the end time then).
"""
from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w


class ConfigError(ValueError):
    """Bad configuration: the message names the key, the value and what is allowed."""


# --------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class Tank:
    shape: str = "cylinder"  # "cylinder" (axis along y) | "box" (MPS; OpenFOAM 2D: box_sway_2d, faltinsen_2000_2d)
    radius: float = 0.235  # m, cylinder radius (D = 0.47 m)
    length: float = 0.94  # m, extent along y (tank axis); a 2D force is per metre times this length
    width: float = 1.0  # m, box only: extent along x
    height: float = 0.5  # m, box only: extent along z
    fill: float = 0.5  # -, liquid depth / diameter (cylinder) or / height (box), in (0, 1)

    @property
    def depth(self) -> float:
        """Still-liquid depth h [m]."""
        return self.fill * (2.0 * self.radius if self.shape == "cylinder" else self.height)

    @property
    def sway_half_extent(self) -> float:
        """Half the tank's extent along the sway axis x [m]: the radius, or width / 2."""
        return self.radius if self.shape == "cylinder" else 0.5 * self.width


@dataclass(frozen=True)
class Motion:
    kind: str = "sine"  # "sine": x(t) = A r(t) sin(2 pi f t + phase) | "table": x(t) (and z(t)) from motion.table
    amplitude: float = 0.015  # m, sway amplitude A of x(t) = A r(t) sin(2 pi f t + phase)
    frequency: float = 1.2  # Hz, f
    ramp_time: float = 0.0  # s, 0 = impulsive start (paper eq. 9); > 0: r(t) = (1 - cos(pi t / T)) / 2 for t < T
    stop_time: float = 0.0  # s, 0 = sway forever; > 0: the tank stops at its first crest after this time
    #                         (velocity zero there) and stays put: a free-decay run (natural frequency)
    phase: float = 0.0  # rad, phase of the sine; pi/2 = start at rest at a crest (x(0) = A, v(0) = 0)
    table: str = ""  # kind = "table": CSV with a header t,x[,z][,pitch] (s, m, m, degrees), >= 4 rows, strictly
    #                  increasing t, covering [0, time.t_end]; a relative path is relative to the case file (or the
    #                  current directory for --set); cubic-spline interpolated (sloshcase.motion.TableMotion)
    pivot: list = field(default_factory=lambda: [0.0, 0.0], hash=False)  # m, (x, z) of the pitch axis (parallel to y) in tank
    #                  coordinates at t = 0 (a table's pitch column turns the tank about it; sloshcase.motion)


@dataclass(frozen=True)
class Fluid:
    rho: float = 1000.0  # kg/m^3, liquid density
    nu: float = 1.0e-6  # m^2/s, liquid kinematic viscosity
    g: float = 9.81  # m/s^2, gravity magnitude (acts along -z)


@dataclass(frozen=True)
class Time:
    t_end: float = 10.0  # s, simulated time
    output_interval: float = 0.05  # s, snapshot (field write) interval; 0 = no snapshots (OpenFOAM: end time only)


SHARED_SECTIONS = {"tank": Tank, "motion": Motion, "fluid": Fluid, "time": Time}
SHARED_CHOICES = {("tank", "shape"): ("cylinder", "box"), ("motion", "kind"): ("sine", "table")}


@dataclass(frozen=True)
class CaseConfig:
    """Base of each solver's full configuration: the case name and the four shared sections; a
    solver's ``Config`` adds its own sections as further fields."""

    case: str
    tank: Tank
    motion: Motion
    fluid: Fluid
    time: Time


@dataclass(frozen=True)
class Shared:
    """The four shared sections of one case, validated together (:func:`validate_shared`)."""

    tank: Tank = Tank()
    motion: Motion = Motion()
    fluid: Fluid = Fluid()
    time: Time = Time()

    def to_dict(self) -> dict:
        return {name: dataclasses.asdict(getattr(self, name)) for name in SHARED_SECTIONS}


# --------------------------------------------------------------------------- building
def coerce(section: str, key: str, value: Any, default: Any) -> Any:
    """``value`` as the type of ``default`` (bool, int, finite float, str, list), else ConfigError."""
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
    if isinstance(default, list):
        if not isinstance(value, list):
            raise ConfigError(f"{where} = {value!r}: expected a list")
        return value
    raise TypeError(where)


def build_section(name: str, cls: type, raw: Any):
    """One section's dataclass from its table: unknown keys refused by name, values coerced."""
    if not isinstance(raw, dict):
        raise ConfigError(f"[{name}] must be a table of key = value pairs")
    valid = [f.name for f in fields(cls)]
    for key in raw:
        if key not in valid:
            raise ConfigError(f"unknown key '{name}.{key}'; valid keys of [{name}]: {', '.join(valid)}")
    defaults = cls()
    return cls(**{k: coerce(name, k, v, getattr(defaults, k)) for k, v in raw.items()})


def merge(base: dict, update: dict) -> dict:
    """Recursive dict merge (``update`` wins); neither input is modified."""
    out = copy.deepcopy(base)
    for k, v in update.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def check(cond: bool, key: str, value: Any, allowed: str) -> None:
    """ConfigError '<key> = <value> is out of range; allowed: <allowed>' unless ``cond``."""
    if not cond:
        raise ConfigError(f"{key} = {value!r} is out of range; allowed: {allowed}")


def check_choices(obj: Any, choices: dict) -> None:
    """``choices``: {(section, key): allowed values}; ``obj`` has the sections as attributes."""
    for (sec, key), allowed in choices.items():
        v = getattr(getattr(obj, sec), key)
        if v not in allowed:
            raise ConfigError(f"{sec}.{key} = {v!r}; allowed: {', '.join(map(str, allowed))}")


def validate_shared(s: Any) -> None:
    """The one set of ranges of the shared sections (see the module docstring for the choices).
    ``s`` is anything with ``tank``, ``motion``, ``fluid``, ``time`` attributes (a solver's Config)."""
    check_choices(s, SHARED_CHOICES)
    t, m, fl, tm = s.tank, s.motion, s.fluid, s.time
    check(0 < t.radius <= 100, "tank.radius", t.radius, "0 < radius <= 100 m")
    check(0 < t.length <= 1000, "tank.length", t.length, "0 < length <= 1000 m")
    check(0 < t.width <= 1000, "tank.width", t.width, "0 < width <= 1000 m")
    check(0 < t.height <= 1000, "tank.height", t.height, "0 < height <= 1000 m")
    check(0.0 < t.fill < 1.0, "tank.fill", t.fill, "0 < fill < 1 (liquid depth / tank height)")
    half = "tank.radius" if t.shape == "cylinder" else "tank.width / 2"
    check(0 <= m.amplitude < t.sway_half_extent, "motion.amplitude", m.amplitude,
          f">= 0 m and < {half} = {t.sway_half_extent:g} m")
    check(0 < m.frequency <= 100, "motion.frequency", m.frequency, "> 0 Hz and <= 100 Hz")
    check(0 <= m.ramp_time <= tm.t_end, "motion.ramp_time", m.ramp_time,
          f">= 0 s and <= time.t_end = {tm.t_end:g} s (0 = impulsive start)")
    check(m.stop_time == 0 or m.stop_time >= m.ramp_time, "motion.stop_time", m.stop_time,
          f"0 (never) or >= motion.ramp_time = {m.ramp_time:g} s")
    check(-2 * math.pi <= m.phase <= 2 * math.pi, "motion.phase", m.phase, "-2 pi <= phase <= 2 pi rad")
    piv = m.pivot
    if not (isinstance(piv, list) and len(piv) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                           and math.isfinite(v) for v in piv)):
        raise ConfigError(f"motion.pivot = {piv!r}: expected [x, z] in metres (two finite numbers)")
    if m.kind == "table":
        validate_table(s)
    else:
        check(m.table == "", "motion.table", m.table, "'' unless motion.kind = 'table'")
    check(0 < fl.rho <= 1e5, "fluid.rho", fl.rho, "0 < rho <= 1e5 kg/m^3")
    check(0 <= fl.nu <= 1, "fluid.nu", fl.nu, "0 <= nu <= 1 m^2/s (0 = inviscid)")
    check(0 <= fl.g <= 100, "fluid.g", fl.g, "0 <= g <= 100 m/s^2")
    check(0 < tm.t_end <= 1e5, "time.t_end", tm.t_end, "0 < t_end <= 1e5 s")
    check(tm.output_interval >= 0, "time.output_interval", tm.output_interval, ">= 0 s (0 = no snapshots)")


#: the largest pitch angle a motion table may reach [degrees] (a sanity bound: sloshing tanks in the
#: literature pitch by 2-10 degrees)
MAX_PITCH_DEG = 30.0


def validate_table(s: Any) -> None:
    """``motion.kind = "table"``: the table reads (one-line MotionError -> ConfigError otherwise), covers
    [0, time.t_end] and keeps the tank's excursion |x(t) - x(0)| below the sway limit; the sine's
    keys other than frequency (a time scale the solvers still use for their output statistics) must
    be left at their defaults."""
    from . import motion as _motion

    m, t, tm = s.motion, s.tank, s.time
    check(m.table != "", "motion.table", m.table, "a CSV file path (t,x[,z][,pitch]) when motion.kind = 'table'")
    for key, val in (("ramp_time", m.ramp_time), ("stop_time", m.stop_time), ("phase", m.phase)):
        check(val == 0.0, f"motion.{key}", val, "0 with motion.kind = 'table' (put the motion itself in the table)")
    try:
        tab = _motion.load_table(m.table)
    except _motion.MotionError as e:
        raise ConfigError(str(e)) from None
    if tab.t0 > 0.0:
        raise ConfigError(f"motion.table = {m.table!r}: starts at t = {tab.t0:g} s; it must start at t <= 0")
    if tab.t1 < tm.t_end:
        raise ConfigError(f"motion.table = {m.table!r}: ends at t = {tab.t1:g} s, before time.t_end = {tm.t_end:g} s")
    if tab.has_pitch:
        th0 = tab.pitch(0.0)[0]
        if abs(th0) > 1e-12:
            raise ConfigError(f"motion.table = {m.table!r}: pitch at t = 0 is {math.degrees(th0):g} degrees; it must be 0 "
                              f"(the tank starts upright, the liquid level)")
        big = math.degrees(tab.rotation_bounds()[0])
        if not big < MAX_PITCH_DEG:
            raise ConfigError(f"motion.table = {m.table!r}: pitch reaches {big:g} degrees; allowed: < {MAX_PITCH_DEG:g}")
    exc = tab.excursion(tm.t_end)
    half = "tank.radius" if t.shape == "cylinder" else "tank.width / 2"
    if not exc < t.sway_half_extent:
        raise ConfigError(f"motion.table = {m.table!r}: the tank moves {exc:g} m from its start; allowed: "
                          f"< {half} = {t.sway_half_extent:g} m")


def gauge_points(raw: Any, tank: Tank, dim: int, key: str = "output.gauges") -> tuple:
    """Wave-gauge positions of ``output.gauges`` as ((x, y), ...) [m] in tank coordinates (fixed to the
    tank: they move with it).  Each entry is x, [x] or [x, y]; y is the position along the tank axis
    (3D only: a 2D case takes y = 0 and refuses any other).  A gauge reads the free-surface elevation z
    (tank coordinates, origin on the axis) over the vertical line through (x, y); it must lie strictly
    inside the tank's cross-section (|x| < R, or < width / 2) and within its length."""
    if not isinstance(raw, list):
        raise ConfigError(f"{key} = {raw!r}: expected a list of gauge positions, e.g. [[0.2], [-0.1, 0.3]]")
    out = []
    half = tank.sway_half_extent
    for g in raw:
        vals = g if isinstance(g, list) else [g]
        if not (1 <= len(vals) <= 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool)
                                             and math.isfinite(c) for c in vals)):
            raise ConfigError(f"{key} entry {g!r}: expected x or [x] or [x, y] in metres (finite numbers)")
        x, y = float(vals[0]), float(vals[1]) if len(vals) == 2 else 0.0
        check(abs(x) < half, f"{key} x", x, f"|x| < {half:g} m (inside the tank)")
        if dim == 2:
            check(y == 0.0, f"{key} y", y, "0 in a 2D case (the x-z section)")
        else:
            check(abs(y) <= 0.5 * tank.length, f"{key} y", y, f"|y| <= tank.length / 2 = {0.5 * tank.length:g} m")
        out.append((x, y))
    return tuple(out)


def resolve_paths(d: dict, base: str | Path) -> dict:
    """``d`` with a relative ``motion.table`` made absolute against the directory ``base`` (that of the
    case file it came from), so that the run folder's config.toml names the file wherever it is read."""
    m = d.get("motion") if isinstance(d, dict) else None
    if isinstance(m, dict) and isinstance(m.get("table"), str) and m["table"] and not Path(m["table"]).is_absolute():
        d = copy.deepcopy(d)
        d["motion"]["table"] = str((Path(base) / m["table"]).resolve())
    return d


def shared_from_dict(d: dict) -> Shared:
    """The shared sections of a case or run-folder dictionary (other sections ignored), validated.
    Keys a file leaves out take the defaults above (the paper's case): one set of defaults."""
    if not isinstance(d, dict):
        raise ConfigError(f"expected a table of sections, got {type(d).__name__}")
    s = Shared(**{name: build_section(name, cls, d.get(name, {})) for name, cls in SHARED_SECTIONS.items()})
    validate_shared(s)
    return s


def load_shared(path: str | Path) -> Shared:
    """The shared sections of a TOML file, or of ``config.toml`` inside a run folder."""
    from .rundir import with_kept_table

    p = Path(path)
    if p.is_dir():  # a run folder: its own copy of a motion table stands in for a moved original
        return shared_from_dict(with_kept_table(read_toml(p / "config.toml"), p))
    return shared_from_dict(read_toml(p))


# --------------------------------------------------------------------------- --set
def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML value (number, bool, array, quoted string) or a bare word."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_override(item: str) -> dict:
    """``section.key=value`` -> ``{section: {key: value}}`` (``case=NAME`` -> ``{"case": NAME}``)."""
    if "=" not in item:
        raise ConfigError(f"--set {item!r}: expected section.key=value")
    lhs, rhs = item.split("=", 1)
    parts = lhs.strip().split(".")
    if len(parts) == 1 and parts[0] == "case":
        return {"case": rhs.strip()}
    if len(parts) != 2 or not all(parts):
        raise ConfigError(f"--set {item!r}: expected section.key=value (e.g. motion.frequency=1.2)")
    return {parts[0]: {parts[1]: parse_value(rhs.strip())}}


# --------------------------------------------------------------------------- TOML files
def read_toml(path: str | Path) -> dict:
    """A TOML file as a dictionary; ConfigError (one line) if unreadable or not TOML."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"cannot read configuration file {str(path)!r}: {e.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def to_toml(d: dict) -> str:
    """A configuration dictionary as TOML text (``tomli_w``; tuples are written as arrays)."""
    try:
        return tomli_w.dumps(_plain(d))
    except TypeError as e:
        raise TypeError(f"cannot write as TOML: {e}") from None
