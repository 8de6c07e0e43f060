#!/usr/bin/env bash
# One-shot set-up on a fresh machine: Python venv with the package (editable) and OpenFOAM.
# Called by `make setup` (and so by `make test`, `make`); safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}

if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
fi
echo "[setup] installing the package and its Python dependencies into .venv"
.venv/bin/pip install -q --upgrade pip >/dev/null 2>&1 || true
.venv/bin/pip install -q -e '.[cuda]'

# OpenFOAM (Debian's package, v1912) for the VOF reference.  Not fatal on a user's machine: without
# it the OpenFOAM tests are skipped and `python -m foam_cases` says OpenFOAM is missing.  Fatal under
# CI (CI=true/1/yes): a CI run must not go green with every OpenFOAM test skipped.
if [ "${SKIP_OPENFOAM:-0}" != "1" ] && ! command -v interFoam >/dev/null 2>&1; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && SUDO="sudo -n"
  if command -v apt-get >/dev/null 2>&1; then
    echo "[setup] installing OpenFOAM (Debian package openfoam) and m4 with apt-get"
    if ! { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends openfoam m4 >/dev/null; }; then
      echo "[setup] OpenFOAM could not be installed with apt-get; OpenFOAM cases and tests will be skipped"
    fi
  else
    echo "[setup] no apt-get on this machine: OpenFOAM not installed; OpenFOAM cases and tests will be skipped"
  fi
fi
if command -v interFoam >/dev/null 2>&1; then
  echo "[setup] OpenFOAM: $(command -v interFoam)"
elif [ "${SKIP_OPENFOAM:-0}" != "1" ] && [[ "$(echo "${CI:-}" | tr A-Z a-z)" =~ ^(1|true|yes)$ ]]; then
  echo "[setup] error: CI=${CI}: OpenFOAM (interFoam) is not on PATH and could not be installed; the OpenFOAM tests must run under CI" >&2
  exit 1
fi
echo "[setup] done"
