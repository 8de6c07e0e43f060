"""Suite-wide checks.

OpenFOAM: on a user's machine the ``openfoam`` tests skip when interFoam is not on PATH, and the
reason is printed once at the end of the run.  Under CI (``CI`` set to true/1/yes, as GitHub and
most CI services do) a missing OpenFOAM is an error before any test runs: otherwise the run goes
green with every OpenFOAM test skipped.
"""
from __future__ import annotations

import os

import pytest

from foam_cases import openfoam


def _ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def pytest_configure(config):
    config._openfoam = openfoam.find()
    if config._openfoam is None and _ci():
        raise pytest.UsageError(f"CI={os.environ['CI']}: {openfoam.missing_message()}; "
                                "the openfoam tests must run under CI")


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if getattr(config, "_openfoam", True) is None:
        terminalreporter.write_line(f"note: the openfoam tests were skipped: {openfoam.missing_message()}")
