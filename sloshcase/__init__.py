"""The case both solvers stand on: what a sloshing run *is*, independent of how it is computed.

``sloshcase`` holds what the MPS solver (``mps``), the OpenFOAM cases (``foam_cases``) and the
judge (``compare``) share, so that none of them imports another:

* :mod:`sloshcase.config`  -- the shared sections ``[tank]``, ``[motion]``, ``[fluid]``, ``[time]`` as
  frozen dataclasses with one set of ranges, ``--set`` parsing, the TOML reader and writer;
* :mod:`sloshcase.cli`     -- the command-line flags the three tools share (declared once);
* :mod:`sloshcase.motion`  -- the prescribed tank motion: the scalar sine functions (plain ``math``:
  ``numba.njit`` compiles them) and the motion objects both solvers evaluate (``from_config``: the
  sine with its phase, or a CSV table through a cubic spline);
* :mod:`sloshcase.provenance` -- git revision, machine name, command line of a run;
* :mod:`sloshcase.rundir`  -- run-folder preparation, the run-folder lock, atomic JSON writing and the
  run's copy of its motion table.

It imports only the standard library and ``tomli_w`` (no numpy, no numba, no solver).
"""
from .config import (ConfigError, Fluid, Motion, SHARED_SECTIONS, Shared, Tank, Time, merge, parse_override,
                     parse_value, read_toml, shared_from_dict, to_toml)
from .rundir import RunFolderError, RunFolderLocked

__all__ = ["ConfigError", "Fluid", "Motion", "SHARED_SECTIONS", "Shared", "Tank", "Time", "merge", "parse_override",
           "parse_value", "read_toml", "shared_from_dict", "to_toml", "RunFolderError", "RunFolderLocked"]
