"""The command-line flags the tools share, declared once (``mps run``, ``python -m foam_cases run``,
``python -m compare run``).

A :class:`Flag` is a shortcut for one ``--set section.key=value``; :func:`add_case_flags` adds
``--set`` and the shared shortcuts (plus a tool's own), :func:`overrides` turns the parsed flags
back into override dictionaries (the ``--set`` ones first, the shortcuts after, so a shortcut
wins), and :func:`add_run_folder_flags` adds ``--out``, ``--resume`` and ``--force``.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass

from .config import ConfigError, parse_override


@dataclass(frozen=True)
class Flag:
    option: str  # "--t-end"
    section: str  # "time"
    key: str  # "t_end"
    type: type  # float | int | str
    help: str

    @property
    def dest(self) -> str:
        return self.option.lstrip("-").replace("-", "_")


#: The shortcuts of the shared sections: the same meaning in every tool.
SHARED_FLAGS = (
    Flag("--freq", "motion", "frequency", float, "sway frequency f [Hz] (motion.frequency)"),
    Flag("--amplitude", "motion", "amplitude", float, "sway amplitude A [m] (motion.amplitude)"),
    Flag("--ramp-time", "motion", "ramp_time", float, "start-up ramp [s]; 0 = impulsive (motion.ramp_time)"),
    Flag("--fill", "tank", "fill", float, "liquid depth / tank height, in (0, 1) (tank.fill)"),
    Flag("--t-end", "time", "t_end", float, "simulated time [s] (time.t_end)"),
)
SHARED = {f.dest: f for f in SHARED_FLAGS}


def add_flag(parser: argparse.ArgumentParser, flag: Flag, **kw) -> None:
    """One flag; ``kw`` may change argparse options (e.g. ``nargs="*"`` for a list of frequencies)."""
    opts = {"type": flag.type, "help": flag.help, "dest": flag.dest, **kw}
    parser.add_argument(flag.option, **opts)


def add_case_flags(parser: argparse.ArgumentParser, extra: tuple[Flag, ...] = ()) -> tuple[Flag, ...]:
    """``--set SECTION.KEY=VALUE`` (repeatable), the shared shortcuts and ``extra`` (a tool's own);
    returns the flags added, for :func:`overrides`."""
    parser.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                        help="override one configuration value (repeatable), e.g. --set motion.frequency=1.2")
    flags = (*SHARED_FLAGS, *extra)
    for f in flags:
        add_flag(parser, f)
    return flags


def add_run_folder_flags(parser: argparse.ArgumentParser, out_type=str) -> None:
    parser.add_argument("--out", type=out_type, help="run folder to create (new or empty; required unless --resume)")
    parser.add_argument("--resume", type=out_type, metavar="RUN_DIR",
                        help="continue the run in RUN_DIR (its config.toml; no other configuration input)")
    parser.add_argument("--force", action="store_true",
                        help="replace the contents of an existing run folder (never one another run is writing)")


def overrides(args: argparse.Namespace, flags: tuple[Flag, ...]) -> list[dict]:
    """The ``--set`` overrides, then one ``{section: {key: value}}`` per shortcut given."""
    out = [parse_override(s) for s in (getattr(args, "set", None) or [])]
    for f in flags:
        v = getattr(args, f.dest, None)
        if v is not None:
            out.append({f.section: {f.key: v}})
    return out


def given_configuration(args: argparse.Namespace, flags: tuple[Flag, ...], also: dict | None = None) -> list[str]:
    """The configuration options given on the command line (for ``--resume``, which takes none)."""
    given = [name for name, value in (also or {}).items() if value not in (None, False)]
    if getattr(args, "set", None):
        given.append("--set")
    return given + [f.option for f in flags if getattr(args, f.dest, None) is not None]


def refuse_with_resume(args: argparse.Namespace, flags: tuple[Flag, ...], also: dict | None = None) -> None:
    given = given_configuration(args, flags, also)
    if given:
        raise ConfigError(f"--resume takes the configuration from RUN_DIR/config.toml; drop {', '.join(given)}")


__all__ = ["Flag", "SHARED_FLAGS", "SHARED", "add_flag", "add_case_flags", "add_run_folder_flags", "overrides",
           "given_configuration", "refuse_with_resume"]
