"""Typed, validated run configuration.

A configuration is a TOML document with the shared sections ``[tank]``, ``[motion]``, ``[fluid]``,
``[time]`` (same meaning for MPS and OpenFOAM, see ``data/case_paper.toml``), the MPS section
``[mps]``, ``[initial]`` (what the liquid looks like at t = 0) and ``[output]``.  Values are data:
nothing in a file is executed.  Unknown keys are rejected by name, every number is range-checked,
and an error is a :class:`ConfigError` whose message is one line naming the key, the value and the
allowed range.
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
    shape: str = "cylinder"  # "cylinder" (axis along y) | "box"
    radius: float = 0.235  # m, cylinder radius
    length: float = 0.94  # m, extent along y (tank axis); 2D forces are per metre times this
    width: float = 1.0  # m, box only: extent along x
    height: float = 0.5  # m, box only: extent along z
    fill: float = 0.5  # -, liquid depth / diameter (cylinder) or / height (box), in (0, 1)


@dataclass(frozen=True)
class Motion:
    amplitude: float = 0.015  # m, sway amplitude A of x(t) = A r(t) sin(2 pi f t)
    frequency: float = 1.2  # Hz, f
    ramp_time: float = 0.0  # s, 0 = impulsive start; > 0: r(t) = (1 - cos(pi t / T)) / 2 for t < T
    stop_time: float = 0.0  # s, 0 = sway forever; > 0: the tank stops at its first crest after this time
    #                         (velocity zero there) and stays put: a free-decay run (natural frequency)


@dataclass(frozen=True)
class Fluid:
    rho: float = 1000.0  # kg/m^3
    nu: float = 1.0e-6  # m^2/s, kinematic viscosity
    g: float = 9.81  # m/s^2, gravity magnitude (acts along -z)


@dataclass(frozen=True)
class Time:
    t_end: float = 10.0  # s, simulated time
    output_interval: float = 0.05  # s, snapshot interval (0 = no snapshots)


@dataclass(frozen=True)
class Initial:
    kind: str = "fill"  # "fill": still liquid up to the fill level | "column": dam-break column
    column_width: float = 0.0  # m, "column" only: extent along x from the wall at x = -width/2
    column_height: float = 0.0  # m, "column" only: height from the floor
    column_length: float = 0.0  # m, "column" 3D only: extent along y from y = -length/2 (0 = whole length)
    relax_iterations: int = 100  # -, initial packing of fluid next to curved walls (0 = raw lattice)
    wave_amplitude: float = 0.0  # m, standing_wave only: amplitude a of the first-mode wave started at t = 0
    relax_step: float = 0.1  # -, shifting coefficient c of the packing, delta r = -c l0^2 grad n / n0


@dataclass(frozen=True)
class MPS:
    dim: int = 2  # 2 (x-z cross-section) | 3
    dx: float = 0.01  # m, initial particle spacing l0
    dt: float = 0.0  # s, time step; 0 = automatic: 0.05 s/m * l0 (the paper's 5e-4 s at 1 cm)
    courant_max: float = 0.2  # -, dt must satisfy dt <= courant_max * l0 / u_ref (u_ref in the docs)
    re_number: float = 2.1  # l0, effective radius of number density, gradient, divergence, surface
    re_laplacian: float = 3.1  # l0, effective radius of the Laplacian (viscosity and PPE)
    gamma: float = 0.01  # -, mixed-source weight of the PPE (Tian & Wan 2019 eq. 7)
    alpha_surface: float = 0.9  # -, surface if |F| > alpha |F|0 (eq. 8)
    beta_surface: float = 0.8  # -, also surface if n < beta n0 (splashes, isolated particles)
    delta_surface: float = 1.0  # -, never surface if n >= delta n0 (a large value turns this off)
    beta_wall: float = 0.9  # -, a wall particle is dry (P = 0) if n < beta_wall n0
    dummy_layers: int = 2  # -, dummy particle layers behind the wall layer (>= 2)
    dummy_pressure: str = "hydrostatic"  # "hydrostatic" | "parent" | "zero": pressure given to dummies
    ppe_rtol: float = 1.0e-8  # -, relative residual of the PPE solve
    ppe_maxiter: int = 5000  # -, iteration limit of the PPE solve
    collision: bool = True  # particle collision model (Lee et al. 2011); off = the paper's scheme alone
    collision_distance: float = 0.8  # l0, pairs closer than this collide (0.5 let 1.2 Hz splashes through the wall)
    collision_restitution: float = 0.2  # -, coefficient of restitution of the collision model
    dtype: str = "float64"  # "float64" | "float32"
    skin: float = 0.3  # l0, extra neighbour-list radius (positions may move this much between lists)
    gradient: str = "symmetric"  # "symmetric" (eq. 4, the paper) | "difference" | "corrected" | "corrected_stab": scheme lab, issue 11
    shift: str = "none"  # "none" | "fickian" | "ops": particle shifting after the correction (scheme lab)
    shift_coef: float = 0.0  # -, A of the shift dr = -A l0^2 S_i per step (scheme lab)
    energy_jump: float = 1.0  # -, stop if the fluid's kinetic energy rises faster than this times
    #                           P_ref = M (g + A omega^2) u_ref over 10 steps (0 = no check; see mps/run.py)


@dataclass(frozen=True)
class Output:
    force_every: int = 1  # steps between rows of forces.csv
    vtu: bool = True  # write VTU snapshots and a .pvd collection
    probes: list = field(default_factory=list)  # [[x, y, z], ...] wall points for pressure probes (m)
    progress: bool = True  # progress bar on stderr
    checkpoint_interval: float = 0.0  # s of simulated time between checkpoints (0 = off; the last 3 kept)


SECTIONS = {
    "tank": Tank,
    "motion": Motion,
    "fluid": Fluid,
    "time": Time,
    "initial": Initial,
    "mps": MPS,
    "output": Output,
}
SHARED_SECTIONS = ("tank", "motion", "fluid", "time")
CHOICES = {
    ("tank", "shape"): ("cylinder", "box"),
    ("initial", "kind"): ("fill", "column"),
    ("mps", "dim"): (2, 3),
    ("mps", "dummy_pressure"): ("hydrostatic", "parent", "zero"),
    ("mps", "dtype"): ("float64", "float32"),
    ("mps", "gradient"): ("symmetric", "difference", "corrected", "corrected_stab"),
    ("mps", "shift"): ("none", "fickian", "ops"),
}


@dataclass(frozen=True)
class Config:
    case: str
    tank: Tank
    motion: Motion
    fluid: Fluid
    time: Time
    initial: Initial
    mps: MPS
    output: Output

    # -- derived quantities -----------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.mps.dim

    @property
    def dt(self) -> float:
        """Time step [s]; 0 in the file means 0.05 s/m * l0."""
        return self.mps.dt if self.mps.dt > 0 else 0.05 * self.mps.dx

    @property
    def fluid_depth(self) -> float:
        """Still-liquid depth h [m]."""
        full = 2.0 * self.tank.radius if self.tank.shape == "cylinder" else self.tank.height
        return self.tank.fill * full

    @property
    def velocity_scale(self) -> float:
        """u_ref = sqrt(2 g h) + A omega [m/s]: free-fall speed over the depth plus tank speed."""
        h = self.fluid_depth
        if self.initial.kind == "column":
            h = max(h, self.initial.column_height)
        return math.sqrt(2.0 * self.fluid.g * h) + self.motion.amplitude * 2 * math.pi * self.motion.frequency

    def to_dict(self) -> dict:
        d = {"case": self.case}
        for name in SECTIONS:
            d[name] = dataclasses.asdict(getattr(self, name))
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
    if isinstance(default, list):
        if not isinstance(value, list):
            raise ConfigError(f"{where} = {value!r}: expected a list")
        return value
    return value


def merge(base: dict, update: dict) -> dict:
    """Recursive dict merge (update wins); neither input is modified."""
    out = copy.deepcopy(base)
    for k, v in update.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def from_dict(d: dict) -> Config:
    """Build and validate a :class:`Config` from a (merged) dictionary."""
    # [foam] belongs to the OpenFOAM side of a shared case file: accepted, not read here.
    unknown = sorted(set(d) - set(SECTIONS) - {"case", "foam"})
    if unknown:
        raise ConfigError(
            f"unknown section or top-level key '{unknown[0]}'; valid: case, {', '.join(SECTIONS)}"
        )
    case = d.get("case", "custom")
    if not isinstance(case, str):
        raise ConfigError(f"case = {case!r}: expected a string")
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
        kwargs = {k: _coerce(name, k, v, getattr(defaults, k)) for k, v in raw.items()}
        built[name] = cls(**kwargs)
    cfg = Config(case=case, **built)
    validate(cfg)
    return cfg


def _range(cond: bool, key: str, value: Any, allowed: str) -> None:
    if not cond:
        raise ConfigError(f"{key} = {value!r} is out of range; allowed: {allowed}")


def validate(cfg: Config) -> None:
    """Range checks. Raises ConfigError naming the first offending key."""
    for (sec, key), allowed in CHOICES.items():
        v = getattr(getattr(cfg, sec), key)
        if v not in allowed:
            raise ConfigError(f"{sec}.{key} = {v!r}; allowed: {', '.join(map(str, allowed))}")
    t, m, fl, tm, m2, ini = cfg.tank, cfg.motion, cfg.fluid, cfg.time, cfg.mps, cfg.initial
    _range(t.radius > 0, "tank.radius", t.radius, "> 0 m")
    _range(t.length > 0, "tank.length", t.length, "> 0 m")
    _range(t.width > 0, "tank.width", t.width, "> 0 m")
    _range(t.height > 0, "tank.height", t.height, "> 0 m")
    _range(0.0 < t.fill < 1.0, "tank.fill", t.fill, "0 < fill < 1 (liquid depth / tank height)")
    _range(m.amplitude >= 0, "motion.amplitude", m.amplitude, ">= 0 m")
    _range(m.frequency > 0, "motion.frequency", m.frequency, "> 0 Hz")
    _range(m.ramp_time >= 0, "motion.ramp_time", m.ramp_time, ">= 0 s")
    _range(m.stop_time == 0 or m.stop_time >= m.ramp_time, "motion.stop_time", m.stop_time,
           f"0 (never) or >= motion.ramp_time = {m.ramp_time:g} s")
    _range(fl.rho > 0, "fluid.rho", fl.rho, "> 0 kg/m^3")
    _range(fl.nu >= 0, "fluid.nu", fl.nu, ">= 0 m^2/s")
    _range(fl.g >= 0, "fluid.g", fl.g, ">= 0 m/s^2")
    _range(tm.t_end > 0, "time.t_end", tm.t_end, "> 0 s")
    _range(tm.output_interval >= 0, "time.output_interval", tm.output_interval, ">= 0 s (0 = no snapshots)")
    size = 2 * t.radius if t.shape == "cylinder" else min(t.width, t.height)
    _range(m2.dx > 0, "mps.dx", m2.dx, "> 0 m")
    _range(m2.dx <= size / 8, "mps.dx", m2.dx, f"<= {size / 8:g} m (at least 8 particles across the tank)")
    _range(m2.dt >= 0, "mps.dt", m2.dt, ">= 0 s (0 = automatic)")
    _range(0 < m2.courant_max <= 1, "mps.courant_max", m2.courant_max, "0 < courant_max <= 1")
    _range(m2.re_number > 1.0, "mps.re_number", m2.re_number, "> 1 (in units of l0)")
    _range(m2.re_laplacian > 1.0, "mps.re_laplacian", m2.re_laplacian, "> 1 (in units of l0)")
    _range(0.0 <= m2.gamma <= 1.0, "mps.gamma", m2.gamma, "0 <= gamma <= 1")
    _range(0.0 < m2.alpha_surface < 1.5, "mps.alpha_surface", m2.alpha_surface, "0 < alpha < 1.5")
    _range(0.0 <= m2.beta_surface < 1.0, "mps.beta_surface", m2.beta_surface, "0 <= beta < 1")
    _range(m2.delta_surface > m2.beta_surface, "mps.delta_surface", m2.delta_surface, "> mps.beta_surface")
    _range(0.0 < m2.beta_wall < 1.0, "mps.beta_wall", m2.beta_wall, "0 < beta_wall < 1")
    need = max(2, math.ceil(max(m2.re_number, m2.re_laplacian)) - 2)
    _range(m2.dummy_layers >= need, "mps.dummy_layers", m2.dummy_layers,
           f">= {need} (wall + dummies must cover the largest effective radius)")
    _range(0.0 < m2.ppe_rtol < 1.0, "mps.ppe_rtol", m2.ppe_rtol, "0 < rtol < 1")
    _range(m2.ppe_maxiter >= 1, "mps.ppe_maxiter", m2.ppe_maxiter, ">= 1")
    _range(0.0 < m2.collision_distance < 1.0, "mps.collision_distance", m2.collision_distance, "0 < d < 1 (l0)")
    _range(0.0 <= m2.collision_restitution <= 1.0, "mps.collision_restitution", m2.collision_restitution, "0 <= e <= 1")
    _range(0.0 <= m2.skin <= 1.0, "mps.skin", m2.skin, "0 <= skin <= 1 (l0)")
    _range(0.0 <= m2.shift_coef <= 1.0, "mps.shift_coef", m2.shift_coef, "0 <= A <= 1")
    _range(m2.shift == "none" or m2.shift_coef > 0.0, "mps.shift_coef", m2.shift_coef, "> 0 when mps.shift is not 'none'")
    _range(m2.dim == 2 or (m2.gradient == "symmetric" and m2.shift == "none"), "mps.gradient", m2.gradient,
           "'symmetric' with mps.dim = 3 (the scheme-lab gradient and shift options are 2D only for now)")
    _range(m2.energy_jump >= 0.0, "mps.energy_jump", m2.energy_jump, ">= 0 (0 = no kinetic-energy check)")
    if ini.kind == "column":
        _range(t.shape == "box", "initial.kind", ini.kind, "'column' needs tank.shape = 'box'")
        _range(0 < ini.column_width <= t.width, "initial.column_width", ini.column_width, f"0 < w <= tank.width = {t.width:g} m")
        _range(0 < ini.column_height <= t.height, "initial.column_height", ini.column_height, f"0 < h <= tank.height = {t.height:g} m")
        _range(0 <= ini.column_length <= t.length, "initial.column_length", ini.column_length, f"0 <= l <= tank.length = {t.length:g} m")
    _range(0.0 <= ini.wave_amplitude < 0.5 * cfg.fluid_depth, "initial.wave_amplitude", ini.wave_amplitude,
           f"0 <= a < half the still depth = {0.5 * cfg.fluid_depth:g} m")
    _range(ini.relax_iterations >= 0, "initial.relax_iterations", ini.relax_iterations, ">= 0")
    _range(0.0 < ini.relax_step <= 0.5, "initial.relax_step", ini.relax_step, "0 < c <= 0.5")
    out = cfg.output
    _range(out.force_every >= 1, "output.force_every", out.force_every, ">= 1 step")
    _range(out.checkpoint_interval >= 0, "output.checkpoint_interval", out.checkpoint_interval, ">= 0 s (0 = off)")
    for p in out.probes:
        if not (isinstance(p, list) and len(p) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)):
            raise ConfigError(f"output.probes entry {p!r}: expected [x, y, z] in metres")
        _check_probe(cfg, [float(c) for c in p])
    # Time-step stability: particles must not cross more than courant_max * l0 per step.
    limit = m2.courant_max * m2.dx / cfg.velocity_scale
    _range(cfg.dt <= limit, "mps.dt", cfg.dt,
           f"<= {limit:.3g} s = courant_max * l0 / u_ref (u_ref = sqrt(2 g h) + A omega = {cfg.velocity_scale:.3g} m/s)")
    _range(cfg.dt <= tm.t_end, "mps.dt", cfg.dt, f"<= time.t_end = {tm.t_end:g} s")


def _check_probe(cfg: Config, p: list) -> None:
    """A probe must lie inside the tank or on its wall (tolerance one particle spacing)."""
    x, y, z = p
    t, tol = cfg.tank, cfg.mps.dx
    if t.shape == "cylinder":
        inside = math.hypot(x, z) <= t.radius + tol and (cfg.dim == 2 or abs(y) <= t.length / 2 + tol)
        what = f"sqrt(x^2 + z^2) <= {t.radius:g} m" + ("" if cfg.dim == 2 else f" and |y| <= {t.length / 2:g} m")
    else:
        inside = abs(x) <= t.width / 2 + tol and abs(z) <= t.height / 2 + tol and (cfg.dim == 2 or abs(y) <= t.length / 2 + tol)
        what = f"|x| <= {t.width / 2:g} m, |z| <= {t.height / 2:g} m"
    if not inside:
        raise ConfigError(f"output.probes point {p} is outside the tank; allowed: {what}")


# --------------------------------------------------------------------------- reading
def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML value (number, bool, array, quoted string) or a bare word."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_override(item: str) -> dict:
    """``section.key=value`` -> ``{section: {key: value}}``."""
    if "=" not in item:
        raise ConfigError(f"--set {item!r}: expected section.key=value")
    lhs, rhs = item.split("=", 1)
    parts = lhs.strip().split(".")
    if len(parts) == 1 and parts[0] == "case":
        return {"case": rhs.strip()}
    if len(parts) != 2 or not all(parts):
        raise ConfigError(f"--set {item!r}: expected section.key=value (e.g. mps.dx=0.005)")
    return {parts[0]: {parts[1]: parse_value(rhs.strip())}}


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


def to_toml(d: dict) -> str:
    """Write a config dictionary as TOML (tables of scalars and lists only)."""

    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        raise TypeError(v)

    lines = []
    for k, v in d.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {val(v)}")
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {val(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"
