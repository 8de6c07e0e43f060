"""Before a run builds its particles: how many there will be, how much memory and time they need,
and a refusal of runs that cannot fit (issue 12, item 4).

Everything here is an *estimate* from the tank geometry and ``mps.dx`` (no particle is generated):

* particle count: the liquid volume / l0^D plus (dummy_layers + 1) wall layers over the wetted
  and dry wall (within a few per cent of :func:`mps.run.build_particles`, tested);
* memory: ``BYTES_PER_PARTICLE`` for the particle arrays (state, work arrays, the host copy of the
  initial state) plus ``BYTES_PER_PAIR`` per neighbour pair (CSR index + matrix value), with the
  pair count of the initial lattice within the neighbour-list radius, plus the interpreter and
  its libraries (``BASE_BYTES``); compared with ``MemAvailable`` of /proc/meminfo;
* time: particles x steps / a stated rate per backend and dimension (``RATES``, measured on this
  project's 2-core machines with 2 numba threads, BENCHMARKS.md); PPE iterations grow with N, so
  for sizes well beyond the measured ones the estimate is optimistic.

A run whose memory estimate exceeds the available memory is refused with one line naming
``mps.dx``; so is one whose time estimate exceeds ``mps.max_estimated_hours`` (0 = no limit).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

from . import config as C
from .physics.lattice import lattice_offsets

#: bytes per particle of a CPU run: CPUState (10 (N, 3) and 8 (N,) arrays), the HostParticles and
#: Layout of the initial state, the PCG vectors (measured: peak RSS grows by 1.35 kB per particle from
#: 1,329 to 41,544 particles, 2D, 35 pairs each, against 900 + 36 x 16 = 1.48 kB here)
BYTES_PER_PARTICLE = 900
#: bytes per neighbour pair: int64 index + float64 PPE matrix value
BYTES_PER_PAIR = 16
#: extra bytes per pair with mps.ppe_solver = "amg": scipy CSR copy of A and the AMG hierarchy
BYTES_PER_PAIR_AMG = 40
#: Python, numpy, scipy, numba and their compiled kernels (peak RSS of a 1,329-particle run: 0.22 GiB)
BASE_BYTES = 250 * 2**20
#: particle-steps per second on this project's 2-core machines with 2 numba threads, rounded down from
#: BENCHMARKS.md "Issue 12, session 8" (2D cylinder 10 mm, 10 s: 2.9e5 with the default SSOR-PCG; the
#: 3D cylinder 20 mm, 10 s: 1.14e5); the CUDA figure is a stated guess (no measurement on a GPU yet)
RATES = {("cpu", 2): 2.5e5, ("cpu", 3): 1.1e5, ("cuda", 2): 1.0e7, ("cuda", 3): 1.0e7}


@dataclass(frozen=True)
class Estimate:
    fluid: int
    wall: int  # wall + dummy particles
    pairs_per_particle: int
    memory_bytes: float
    available_bytes: float | None
    steps: int
    rate: float  # particle-steps/s assumed
    wall_time_s: float
    adaptive: bool

    @property
    def particles(self) -> int:
        return self.fluid + self.wall

    def line(self) -> str:
        """One line for the user, before the first step."""
        avail = f" of {_gib(self.available_bytes)} available" if self.available_bytes else ""
        steps = f"{'at least ' if self.adaptive else ''}{self.steps:,} steps"  # adaptive: all at mps.dt_max
        return (f"estimate: {self.particles:,} particles ({self.fluid:,} fluid), memory ~{_gib(self.memory_bytes)}{avail}, "
                f"{steps}, wall time {'at least ' if self.adaptive else ''}~{_duration(self.wall_time_s)} at {self.rate:.2g} particle-steps/s "
                f"(a stated rate, not a measurement of this machine)")


def _gib(b: float) -> str:
    return f"{b / 2**30:.2f} GiB" if b < 2**40 else f"{b / 2**40:.1f} TiB"


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    if s < 3 * 86400:
        return f"{s / 3600:.1f} h"
    if s < 365 * 86400:
        return f"{s / 86400:.0f} days"
    return f"{s / (365 * 86400):.1f} years"


def _segment_area(radius: float, depth: float) -> float:
    """Area of the circular segment of depth ``depth`` (from the bottom) of a circle [m^2]."""
    d = min(max(depth, 0.0), 2 * radius)
    a = radius - d
    return radius * radius * math.acos(a / radius) - a * math.sqrt(max(radius * radius - a * a, 0.0))


def particle_counts(cfg: C.Config) -> tuple[int, int]:
    """(fluid, wall + dummy) particle counts of the case's layout, from the geometry alone."""
    t, m, ini = cfg.tank, cfg.mps, cfg.initial
    l0, layers, dim = m.dx, m.dummy_layers + 1, m.dim
    if t.shape == "cylinder":
        R = t.radius
        fluid = _segment_area(R, t.fill * 2 * R) / l0 ** 2
        ring = sum(max(8, round(2 * math.pi * (R + (k + 0.5) * l0) / l0)) for k in range(layers))
        if dim == 2:
            return int(round(fluid)), int(ring)
        ny = max(1, round(t.length / l0))
        disc = math.pi * R * R / l0 ** 2
        return int(round(fluid * ny)), int(ring * (ny + 2 * layers) + 2 * layers * disc)
    nx, nz = round(t.width / l0), round(t.height / l0)
    ny = round(t.length / l0) if dim == 3 else 1
    if ini.kind == "column":
        fx = min(ini.column_width, t.width) / t.width
        fz = min(ini.column_height, t.height) / t.height
        fy = (min(ini.column_length, t.length) / t.length if ini.column_length > 0 else 1.0) if dim == 3 else 1.0
    else:
        fx, fy, fz = 1.0, 1.0, t.fill
    interior = nx * ny * nz
    total = (nx + 2 * layers) * (nz + 2 * layers) * ((ny + 2 * layers) if dim == 3 else 1)
    return int(round(interior * fx * fy * fz)), int(total - interior)


def available_memory() -> float | None:
    """MemAvailable of /proc/meminfo [bytes]; None where it cannot be read."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def estimate(cfg: C.Config, backend: str = "cpu", t_end: float | None = None) -> Estimate:
    m = cfg.mps
    fluid, wall = particle_counts(cfg)
    n = fluid + wall
    cutoff = max(m.re_number, m.re_laplacian) * m.dx + m.skin * m.dx
    pairs = len(lattice_offsets(m.dim, m.dx, cutoff))
    per_pair = BYTES_PER_PAIR + (BYTES_PER_PAIR_AMG if getattr(m, "ppe_solver", "pcg_jacobi") == "amg" else 0)
    mem = BASE_BYTES + n * (BYTES_PER_PARTICLE + pairs * per_pair)
    t_end = cfg.time.t_end if t_end is None else t_end
    adaptive = getattr(m, "dt_mode", "fixed") == "adaptive"
    dt = cfg.dt_max if adaptive else cfg.dt
    steps = int(math.ceil(t_end / dt - 1e-9)) if adaptive else int(math.floor(t_end / dt + 1e-9))  # as mps.run
    rate = RATES.get((backend, m.dim), RATES[("cpu", m.dim)])
    return Estimate(fluid=fluid, wall=wall, pairs_per_particle=pairs, memory_bytes=float(mem),
                    available_bytes=available_memory(), steps=steps, rate=rate, wall_time_s=n * steps / rate,
                    adaptive=adaptive)


def check(cfg: C.Config, est: Estimate) -> None:
    """Refuse (ConfigError, one line naming mps.dx) a run that would not fit in memory or whose time
    estimate exceeds mps.max_estimated_hours."""
    m = cfg.mps
    if est.available_bytes is not None and est.memory_bytes > est.available_bytes:
        raise C.ConfigError(
            f"mps.dx = {m.dx:g} m: about {est.particles:,} particles need ~{_gib(est.memory_bytes)} of memory "
            f"(estimate), only {_gib(est.available_bytes)} available; coarsen mps.dx")
    limit = m.max_estimated_hours
    if limit > 0 and est.wall_time_s > limit * 3600:
        raise C.ConfigError(
            f"mps.dx = {m.dx:g} m: about {est.particles:,} particles x {est.steps:,} steps, ~{_duration(est.wall_time_s)} "
            f"of wall time (estimate at {est.rate:.2g} particle-steps/s; memory ~{_gib(est.memory_bytes)}) > "
            f"mps.max_estimated_hours = {limit:g} h; "
            f"coarsen mps.dx or raise mps.max_estimated_hours (0 = no limit)")
