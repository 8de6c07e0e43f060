"""Reading the shared TOML files (case definitions, run folders' config.toml, data/*.toml)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from sloshcase.config import ConfigError  # one error class for bad input, whichever layer finds it


def load_toml(path) -> dict:
    """Read a TOML file, or ``config.toml`` inside a run folder, with a clear error."""
    p = Path(path)
    if p.is_dir():
        p = p / "config.toml"
    if not p.is_file():
        raise ConfigError(f"no such TOML file: {p}")
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: {e}") from e


def repo_root() -> Path:
    """The repository root (the folder holding data/ and compare/)."""
    return Path(__file__).resolve().parent.parent


def data_dir() -> Path:
    return repo_root() / "data"
