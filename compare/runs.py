"""Run folders (SPEC 6) read into one tidy record, whichever solver wrote them.

A run folder holds ``forces.csv`` (header exactly ``t,x_tank,Fx,Fy,Fz``, SI, whole tank),
``config.toml`` (merged: [tank], [motion], [fluid], [time] and [mps] or [foam]),
``provenance.json``, ``summary.json`` and snapshots (``snapshots.pvd`` + ``snapshots/*.vtu``).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sloshcase.config import Shared, shared_from_dict
from sloshcase.rundir import with_kept_table

from .config import ConfigError, load_toml

FORCES_HEADER = ["t", "x_tank", "Fx", "Fy", "Fz"]

#: summary.json keys holding a run's resolution [m]: MPS particle spacing l0, OpenFOAM cell size h.
RESOLUTION_KEYS = {"mps": "l0_m", "openfoam": "cell_size_m"}


@dataclass
class Run:
    """One solver run: its force history and what describes it.

    t [s], x_tank [m], fx, fy, fz [N] (liquid on tank, whole tank); solver: 'mps' | 'openfoam';
    frequency [Hz] and amplitude [m] of the sway; resolution [m] (particle spacing or cell size);
    dim: 2 or 3; config / provenance / summary: the folder's files as dictionaries; case: the shared
    sections of config.toml, typed and validated (sloshcase)."""
    path: Path
    solver: str
    t: np.ndarray
    x_tank: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    fz: np.ndarray
    config: dict
    provenance: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)

    @property
    def case(self) -> Shared:
        """[tank], [motion], [fluid], [time] of the run's config.toml, typed (one set of defaults)."""
        if getattr(self, "_case", None) is None:
            try:
                self._case = shared_from_dict(with_kept_table(self.config, self.path))
            except ConfigError as e:
                raise ConfigError(f"{self.path / 'config.toml'}: {e}") from None
        return self._case

    @property
    def frequency(self) -> float:
        return self.case.motion.frequency

    @property
    def amplitude(self) -> float:
        return self.case.motion.amplitude

    @property
    def ramp_time(self) -> float:
        return self.case.motion.ramp_time

    @property
    def label(self) -> str:
        return {"mps": "MPS", "openfoam": "OpenFOAM"}.get(self.solver, self.solver)

    @property
    def dim(self) -> int:
        case = str(self.config.get("case", ""))
        if "dim" in self.config.get(self.solver_section, {}):
            return int(self.config[self.solver_section]["dim"])
        return 2 if case.endswith("_2d") or self.summary.get("dim") == 2 else 3

    @property
    def solver_section(self) -> str:
        return "mps" if self.solver == "mps" else "foam"

    @property
    def resolution(self) -> float | None:
        """Particle spacing l0 or cell size h [m] of the run: what its summary.json says (both solvers
        write it, RESOLUTION_KEYS), else an explicit mps.dx / foam.cell_size; None if neither says."""
        v = self.summary.get(RESOLUTION_KEYS.get(self.solver, ""))
        if isinstance(v, (int, float)) and v > 0:
            return float(v)
        key = "dx" if self.solver == "mps" else "cell_size"
        v = self.config.get(self.solver_section, {}).get(key)
        return float(v) if isinstance(v, (int, float)) and v > 0 else None

    @property
    def snapshots_pvd(self) -> Path | None:
        p = self.path / "snapshots.pvd"
        return p if p.is_file() else None


def read_forces(path) -> np.ndarray:
    """forces.csv as an (n, 5) array, checking the header of SPEC 6 and the time column."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no forces.csv at {p}")
    with open(p) as fh:
        header = fh.readline().strip().split(",")
    if [h.strip() for h in header] != FORCES_HEADER:
        raise ConfigError(f"{p}: header {header} is not {','.join(FORCES_HEADER)}")
    data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[0] < 2 or data.shape[1] != 5:
        raise ConfigError(f"{p}: expected >= 2 rows of 5 columns, got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        bad = int(np.argmax(~np.all(np.isfinite(data), axis=1)))
        raise ConfigError(f"{p}: non-finite value in data row {bad + 1}")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ConfigError(f"{p}: time column is not strictly increasing")
    return data


def _json(path: Path) -> dict:
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ConfigError(f"{path}: {e}") from e


def detect_solver(config: dict, provenance: dict) -> str:
    if "mps" in config:
        return "mps"
    if "foam" in config:
        return "openfoam"
    s = str(provenance.get("solver", "")).lower()
    if s in ("mps", "openfoam"):
        return s
    raise ConfigError("cannot tell the solver: config.toml has neither [mps] nor [foam]")


def load_run(path) -> Run:
    """Read one run folder."""
    p = Path(path)
    if not p.is_dir():
        raise ConfigError(f"no run folder {p}")
    config = load_toml(p / "config.toml")
    for sec, key in (("motion", "frequency"), ("motion", "amplitude")):
        if key not in config.get(sec, {}):
            raise ConfigError(f"{p / 'config.toml'}: missing {sec}.{key}")
    prov = _json(p / "provenance.json")
    summ = _json(p / "summary.json")
    d = read_forces(p / "forces.csv")
    return Run(path=p, solver=detect_solver(config, prov), t=d[:, 0], x_tank=d[:, 1], fx=d[:, 2],
               fy=d[:, 3], fz=d[:, 4], config=config, provenance=prov, summary=summ)


def find_runs(root) -> list[Run]:
    """Every run folder (a folder holding forces.csv and config.toml) under ``root``."""
    root = Path(root)
    out = []
    for f in sorted(root.rglob("forces.csv")):
        if (f.parent / "config.toml").is_file():
            out.append(load_run(f.parent))
    return out


def same_frequency(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)
