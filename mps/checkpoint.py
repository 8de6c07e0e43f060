"""Checkpoints of an MPS run: the full host state at one step, written atomically.

Layout: ``RUN_DIR/checkpoints/ckpt_<step>.npz``, the newest ``KEEP`` kept.  Each file holds every
:class:`HostParticles` array (the pressure ``p`` is also the PPE warm start), ``pos_at_list`` (the
positions the neighbour list was built from, so that a restored run rebuilds the same list and
rebuilds it again at the same steps as the uninterrupted run), the PPE iteration history, and a JSON
header (format version, step, t, hash of the merged configuration, dtype, particle count, the
output schedule).  Only plain arrays: read with ``np.load(allow_pickle=False)``.
"""
from __future__ import annotations

import hashlib
import json
import os
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .backends.base import HostParticles

FORMAT_VERSION = 1
KEEP = 3
DIRNAME = "checkpoints"
_ARRAYS = [f.name for f in fields(HostParticles)]


class CheckpointError(RuntimeError):
    """A checkpoint file cannot be used (the message says which and why, on one line)."""


@dataclass
class Checkpoint:
    path: Path
    header: dict
    host: HostParticles
    pos_at_list: np.ndarray
    ppe_iters: np.ndarray
    solver: dict = field(default_factory=dict)  # the PPE solver's own arrays (Backend.solver_state), "solver_*" in the file

    @property
    def t(self) -> float:
        return float(self.header["t"])

    @property
    def step(self) -> int:
        return int(self.header["step"])


def config_hash(config_toml: str) -> str:
    """SHA-256 of the merged configuration as written to config.toml."""
    return hashlib.sha256(config_toml.encode()).hexdigest()


def save(run_dir: Path, host: HostParticles, pos_at_list: np.ndarray, ppe_iters, header: dict, keep: int = KEEP,
         solver: dict | None = None) -> Path:
    """Write ``ckpt_<step>.npz`` via a temporary file + os.replace, then delete all but the newest ``keep``.
    ``solver``: arrays of the PPE solver's state (the AMG set-up's matrix), stored as ``solver_<name>``."""
    d = Path(run_dir) / DIRNAME
    d.mkdir(exist_ok=True)
    hdr = {"format_version": FORMAT_VERSION, **header, "n_particles": int(host.size), "dtype": str(host.pos.dtype)}
    arrays = {name: getattr(host, name) for name in _ARRAYS}
    arrays.update({f"solver_{k}": np.asarray(v) for k, v in (solver or {}).items()})
    final = d / f"ckpt_{int(header['step']):09d}.npz"
    tmp = d / (final.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, header=np.array(json.dumps(hdr)), pos_at_list=pos_at_list,
                 ppe_iters=np.asarray(ppe_iters, dtype=np.int64), **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, final)
    for old in list_checkpoints(run_dir)[:-keep]:
        old.unlink(missing_ok=True)
    return final


def list_checkpoints(run_dir: Path) -> list[Path]:
    """Checkpoint files, oldest first (by step number in the name)."""
    d = Path(run_dir) / DIRNAME
    return sorted(d.glob("ckpt_*.npz")) if d.is_dir() else []


def load(path: Path, cfg_hash: str, n_particles: int, dtype) -> Checkpoint:
    """Read and check one checkpoint; CheckpointError (one line) if it is corrupt or incompatible."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise CheckpointError(f"checkpoint {path.name}: unreadable (not an .npz archive: truncated or overwritten)")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        hdr = json.loads(str(data.pop("header")))
    except Exception as e:  # truncated zip, bad CRC, not an npz, object arrays, bad JSON...
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise CheckpointError(f"checkpoint {path.name}: unreadable ({msg})") from None
    if hdr.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {path.name}: format version {hdr.get('format_version')!r}, "
                              f"this solver reads {FORMAT_VERSION}")
    if hdr.get("config_hash") != cfg_hash:
        raise CheckpointError(f"checkpoint {path.name}: written for another configuration than config.toml")
    missing = [k for k in [*_ARRAYS, "pos_at_list", "ppe_iters"] if k not in data]
    if missing:
        raise CheckpointError(f"checkpoint {path.name}: missing arrays {', '.join(missing)}")
    if hdr.get("n_particles") != n_particles or data["pos"].shape != (n_particles, 3):
        raise CheckpointError(f"checkpoint {path.name}: {hdr.get('n_particles')} particles, the case has {n_particles}")
    if data["pos"].dtype != np.dtype(dtype):
        raise CheckpointError(f"checkpoint {path.name}: dtype {data['pos'].dtype}, the run uses {np.dtype(dtype)}")
    for k in ("pos", "vel", "p", "pos_at_list"):
        if not np.all(np.isfinite(data[k])):
            raise CheckpointError(f"checkpoint {path.name}: non-finite values in '{k}'")
    host = HostParticles(**{k: data[k] for k in _ARRAYS})
    solver = {k[len("solver_"):]: v for k, v in data.items() if k.startswith("solver_")}
    return Checkpoint(path, hdr, host, data["pos_at_list"], data["ppe_iters"], solver)


def latest_valid(run_dir: Path, cfg_hash: str, n_particles: int, dtype, warn=print) -> Checkpoint:
    """The newest checkpoint that loads; each one skipped is reported through ``warn`` (one line)."""
    files = list_checkpoints(run_dir)
    if not files:
        raise CheckpointError(f"no checkpoint in {Path(run_dir) / DIRNAME} (set output.checkpoint_interval > 0)")
    for f in reversed(files):
        try:
            return load(f, cfg_hash, n_particles, dtype)
        except CheckpointError as e:
            warn(f"{e}; trying the previous one")
    raise CheckpointError(f"no valid checkpoint in {Path(run_dir) / DIRNAME} ({len(files)} tried)")
