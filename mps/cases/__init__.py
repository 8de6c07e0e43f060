"""Registered cases: small builders (geometry + initial state) with their default parameters.

``mps cases`` lists them.  Each case has a docstring with the setup and the reference, a dict of
defaults (merged under the user's file and ``--set`` overrides) and a builder that turns a
validated :class:`mps.config.Config` into a :class:`mps.cases.geometry.Layout`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..config import Config, ConfigError
from ..physics.lattice import LatticeConstants
from . import geometry
from .relax import relax_fluid


@dataclass(frozen=True)
class Case:
    name: str
    doc: str
    defaults: dict
    build: Callable[[Config], geometry.Layout]


REGISTRY: dict[str, Case] = {}


def register(name: str, defaults: dict):
    def deco(fn):
        REGISTRY[name] = Case(name, (fn.__doc__ or "").strip(), defaults, fn)
        return fn

    return deco


def get_case(name: str) -> Case:
    if name not in REGISTRY:
        raise ConfigError(f"unknown case {name!r}; registered cases: {', '.join(REGISTRY)}")
    return REGISTRY[name]


def _jitter(p: np.ndarray, amp: float, dim: int) -> np.ndarray:
    """Each particle moved by a uniform random offset in [-amp, amp] per axis (seed 0: runs repeat); y kept in 2D."""
    d = np.random.default_rng(0).uniform(-amp, amp, p.shape)
    if dim == 2:
        d[:, 1] = 0.0
    return p + d


def _cylinder(cfg: Config) -> geometry.Layout:
    t, m = cfg.tank, cfg.mps
    if t.shape != "cylinder":
        raise ConfigError(f"tank.shape = {t.shape!r}: this case needs 'cylinder'")
    if m.dim == 2:
        lay = geometry.cylinder_2d(t.radius, t.fill, m.dx, m.dummy_layers)
    else:
        lay = geometry.cylinder_3d(t.radius, t.length, t.fill, m.dx, m.dummy_layers)
    r_max, y_max = t.radius - 0.5 * m.dx, t.length / 2 - 0.5 * m.dx

    def inside(p):
        r = np.hypot(p[:, 0], p[:, 2])
        s = np.where(r > r_max, r_max / np.maximum(r, 1e-30), 1.0)
        p[:, 0] *= s
        p[:, 2] *= s
        if m.dim == 3:
            np.clip(p[:, 1], -y_max, y_max, out=p[:, 1])
        return p

    if cfg.initial.jitter > 0:
        lay.fluid = inside(_jitter(lay.fluid, cfg.initial.jitter * m.dx, m.dim))
    if cfg.initial.relax_iterations > 0:
        lc = LatticeConstants.build(m.dim, m.dx, m.re_number, m.re_laplacian)

        lay.fluid, lay.relax_stats = relax_fluid(lay.fluid, lay.wall, lc, inside, cfg.initial.relax_iterations,
                                                 cfg.initial.relax_step)
    return lay


def _box(cfg: Config) -> geometry.Layout:
    t, m, ini = cfg.tank, cfg.mps, cfg.initial
    if t.shape != "box":
        raise ConfigError(f"tank.shape = {t.shape!r}: this case needs 'box'")
    W, H, L = t.width, t.height, t.length
    big = 10 * max(W, H, L)
    if ini.kind == "column":
        cl = ini.column_length if ini.column_length > 0 else L
        region = ((-W / 2, -W / 2 + ini.column_width), (-L / 2, -L / 2 + cl), (-H / 2, -H / 2 + ini.column_height))
    else:
        region = ((-big, big), (-big, big), (-big, -H / 2 + t.fill * H))
    lay = geometry.box(W, H, L, m.dim, m.dx, m.dummy_layers, region)
    if ini.jitter > 0:  # kept half a spacing inside the walls, as the lattice is
        f = _jitter(lay.fluid, ini.jitter * m.dx, m.dim)
        h = 0.5 * m.dx
        np.clip(f[:, 0], -W / 2 + h, W / 2 - h, out=f[:, 0])
        np.clip(f[:, 2], -H / 2 + h, H / 2 - h, out=f[:, 2])
        if m.dim == 3:
            np.clip(f[:, 1], -L / 2 + h, L / 2 - h, out=f[:, 1])
        lay.fluid = f
    return lay


_PAPER = {"tank": {"shape": "cylinder", "radius": 0.235, "length": 0.94, "fill": 0.5},
          "motion": {"amplitude": 0.015, "frequency": 1.2, "ramp_time": 0.0}}


@register("cylinder_sway", {**_PAPER, "mps": {"dim": 3, "dx": 0.02}, "time": {"t_end": 10.0}})
def cylinder_sway(cfg):
    """Tian & Wan 2019 / Kobayashi et al. 1989: horizontal cylinder D = 0.47 m, L = 0.94 m with flat
    end caps, half full, swayed x = A sin(2 pi f t), A = 0.015 m, f = 1.0-1.4 Hz (3D).
    Paper: l0 = 0.01 m, 79,258 fluid and 137,380 particles in all, dt = 5e-4 s.
    Run: mps run cylinder_sway --dx 0.02 --freq 1.2 --t-end 10 --out runs/cyl3d"""
    return _cylinder(cfg)


@register("cylinder_sway_2d", {**_PAPER, "mps": {"dim": 2, "dx": 0.005}, "time": {"t_end": 10.0}})
def cylinder_sway_2d(cfg):
    """x-z cross-section of cylinder_sway (2D; forces per metre times L = 0.94 m).
    Linear theory reduces the 3D tank to this section exactly (SPEC 5).
    Run: mps run cylinder_sway_2d --dx 0.005 --freq 1.2 --t-end 10 --out runs/cyl2d"""
    return _cylinder(cfg)


@register("hydrostatic_cylinder", {"tank": _PAPER["tank"], "motion": {"amplitude": 0.0},
                                   "mps": {"dim": 2, "dx": 0.01}, "time": {"t_end": 2.0, "output_interval": 0.1}})
def hydrostatic_cylinder(cfg):
    """The paper's tank at rest (2D by default, --set mps.dim=3 for 3D): after settling the
    pressure is rho g depth and Fz = -(weight of the liquid), Fx = 0.
    Run: mps run hydrostatic_cylinder --t-end 2 --out runs/hydro"""
    return _cylinder(cfg)


@register("box_sway", {"tank": {"shape": "box", "width": 1.0, "height": 0.6, "length": 0.1, "fill": 0.5},
                       "motion": {"amplitude": 0.01, "frequency": 0.7},
                       "mps": {"dim": 2, "dx": 0.01}, "time": {"t_end": 5.0}})
def box_sway(cfg):
    """Rectangular tank (width along x, height along z; length along y in 3D) under sway.
    Linear theory: omega_n^2 = g k_n tanh(k_n h), k_n = n pi / width (first mode 0.758 Hz at the
    defaults: width 1 m, depth 0.3 m).
    Run: mps run box_sway --freq 0.7 --t-end 5 --out runs/box"""
    return _box(cfg)


@register("faltinsen_2000", {"tank": {"shape": "box", "width": 1.73, "height": 1.15, "length": 0.1, "fill": 0.6 / 1.15},
                             "motion": {"amplitude": 0.032, "frequency": 1.0 / 1.3, "phase": 0.5 * np.pi},
                             "output": {"gauges": [[-1.73 / 2 + 0.05], [1.73 / 2 - 0.05]]},
                             "mps": {"dim": 2, "dx": 0.02}, "time": {"t_end": 10.0, "output_interval": 0.1}})
def faltinsen_2000(cfg):
    """Faltinsen et al. 2000 (J. Fluid Mech. 407, Fig. 7), 2D: rectangular tank breadth 1.73 m,
    still water depth 0.6 m (tank height 1.15 m), swayed x = A sin(2 pi t / T + pi / 2), A = 0.032 m,
    T = 1.3 s: from rest at a crest, tank acceleration -A w^2 cos(w t), as in PySPH's
    sloshing_tank_horizontal.py example, which compares with the same digitised data (the data do not
    state the start; the impulsive sine lags them by 0.22-0.35 s, BENCHMARKS.md).  Wave gauges 0.05 m
    from each wall (gauges.csv z_0: x = -0.815 m, the left wall, where PySPH's example reads the data's
    gauge; z_1: x = +0.815 m; elevation in box coordinates, still level z = -0.575 + 0.6 = 0.025 m).
    Experiment: data/faltinsen2000_sway_wave.csv (elevation above the still level, digitised by PySPH);
    scripts/validate_faltinsen.py scores a run against it.
    Run: mps run faltinsen_2000 --dx 0.02 --t-end 10 --out runs/faltinsen"""
    return _box(cfg)


#: the Akyildiz & Unal 2006 pitch case's tank motion (data/akyildiz_unal2006_pitch_motion.csv, theta = 4 deg sin 2t)
AKYILDIZ_MOTION = str(Path(__file__).resolve().parents[2] / "data" / "akyildiz_unal2006_pitch_motion.csv")
#: its transducers 2 (+x wall, 0.17 m above the floor) and 8 (-x wall, 0.45 m), tank coordinates [m]
AKYILDIZ_PROBES = [[0.46, 0.0, -0.31 + 0.17], [-0.46, 0.0, -0.31 + 0.45]]


@register("akyildiz_2006", {"tank": {"shape": "box", "width": 0.92, "height": 0.62, "length": 0.46, "fill": 0.75},
                            "motion": {"kind": "table", "table": AKYILDIZ_MOTION, "amplitude": 0.0,
                                       "frequency": 1.0 / math.pi, "pivot": [0.0, -0.31]},
                            "output": {"probes": AKYILDIZ_PROBES},
                            "mps": {"dim": 2, "dx": 0.01}, "time": {"t_end": 10.0, "output_interval": 0.1}})
def akyildiz_2006(cfg):
    """Akyildiz & Unal 2006 (Ocean Eng. 33:2135, Fig. 5), 2D x-z section: rectangular tank 0.92 m long
    (x), 0.62 m high, 0.46 m wide (y, the force's scale), 75 % full (water 0.465 m), pitched
    theta(t) = 4 deg sin(2 t) from the upright tank at rest (a motion table, motion.pivot at the
    floor's centre as in PySPH's sloshing_tank_pitch.py, which compares with the same data; the paper's
    pivot was not re-read).  Pressure probes at the transducers 2 (+x wall, 0.17 m above the floor) and
    8 (-x wall, 0.45 m).  Experiment: data/akyildiz_unal2006_pitch_pressure.csv (kPa, digitised by
    PySPH); scripts/validate_akyildiz.py scores a run against it.
    Run: mps run akyildiz_2006 --dx 0.01 --t-end 10 --out runs/akyildiz"""
    return _box(cfg)


@register("dam_break", {"tank": {"shape": "box", "width": 0.584, "height": 0.35, "length": 0.1, "fill": 0.5},
                        "initial": {"kind": "column", "column_width": 0.146, "column_height": 0.292},
                        "motion": {"amplitude": 0.0}, "mps": {"dim": 2, "dx": 0.004},
                        "output": {"front": True},
                        "time": {"t_end": 1.0, "output_interval": 0.02}})
def dam_break(cfg):
    """Water column (a wide, 2a high, a = 0.146 m) collapsing in a box 4a wide (Koshizuka & Oka
    1996; Martin & Moyce 1952): front position Z = x/a against T = t sqrt(2g/a); the front reaches
    the far wall (Z = 4) at T ~ 3.2, t ~ 0.28 s.  Data: data/martin_moyce1952_dambreak_front.csv,
    data/koshizuka_oka1996_dambreak_front.csv; front.csv (output.front, mps.diagnostics.front) holds
    the front's distance from the left wall; scripts/validate_dambreak.py scores it.  The lattice
    holds the particles whose centres lie inside the column, so the liquid is floor(a / l0) l0 wide
    and floor(2a / l0 + 1/2) l0 high (0.144 x 0.292 m at 4 mm, 0.144 x 0.288 m at 8 mm).
    Run: mps run dam_break --t-end 0.4 --out runs/dam"""
    return _box(cfg)


@register("standing_wave", {"tank": {"shape": "box", "width": 0.47, "height": 0.3008, "length": 0.94, "fill": 0.78125},
                            "motion": {"amplitude": 0.0}, "initial": {"wave_amplitude": 0.01175},
                            "mps": {"dim": 2, "dx": 0.0094}, "time": {"t_end": 4.0, "output_interval": 0.1}})
def standing_wave(cfg):
    """First-mode standing wave in a rectangular tank at rest (issue 11: the scheme without the
    curved wall).  Width L (tank.width), still depth h = fill * height; defaults L = 0.47 m,
    h = 0.235 m = 25 l0 (the half-full cylinder's analogue), a = 0.05 h.  The liquid starts with a
    flat surface and the linear potential-flow velocity of eta = a sin(k x) sin(w t):
        u = a w cosh(k (z + h)) cos(k x) / sinh(k h),  w = a w sinh(k (z + h)) sin(k x) / sinh(k h),
    k = pi / L, z from the still surface.  Linear theory: w^2 = g k tanh(k h) (1.2342 Hz at the
    defaults).  Viscous decay of the amplitude, exp(-zeta w t): free-slip walls (bulk only, Lamb)
    zeta = 2 nu k^2 / w (1.2e-5 for water at the defaults); no-slip floor and side walls, 2D
    Stokes layers (dissipation rho U^2 / 2 sqrt(nu w / 2) per unit wall area):
        zeta_BL = sqrt(nu / (2 w)) [1 + k (L - 2 h) / sinh(2 k h)] / L   (5.4e-4 at the defaults).
    H / l0 = 25, 50, 100: --dx 0.0094, 0.0047, 0.00235 (keep height = depth + 7 l0, fill to match).
    Screening driver with the energy ledger: scripts/damping_lab.py.
    Run: mps run standing_wave --t-end 4 --out runs/sw25"""
    lay = _box(cfg)
    lay.velocity = standing_wave_velocity(cfg, lay.fluid)
    return lay


def standing_wave_velocity(cfg, fluid_pos):
    """(Nf, 3) linear first-mode velocity of the standing_wave case at fluid_pos (docstring above)."""
    t = cfg.tank
    h = t.fill * t.height
    z_s = -t.height / 2 + h
    k = np.pi / t.width
    w = np.sqrt(cfg.fluid.g * k * np.tanh(k * h))
    amp = cfg.initial.wave_amplitude * w / np.sinh(k * h)
    x, zz = fluid_pos[:, 0], np.maximum(fluid_pos[:, 2] - (z_s - h), 0.0)
    vel = np.zeros_like(fluid_pos)
    vel[:, 0] = amp * np.cosh(k * zz) * np.cos(k * x)
    vel[:, 2] = amp * np.sinh(k * zz) * np.sin(k * x)
    return vel
