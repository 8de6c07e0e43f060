# The Makefile holds no logic of its own: every target calls a command-line tool.
#   make          laptop-sized demonstration, end to end
#   make test     the test suite (does the set-up first); under CI=true a missing OpenFOAM fails it
#   make test-all the test suite with the slow tier (3D runs of seconds, every case's CUDA one-step run)
#   make setup    .venv + package + OpenFOAM (apt-get)
PY      := .venv/bin/python
STAMP   := .venv/.setup-stamp
RES     ?= coarse
BACKEND ?= cpu
NP      ?= 1
export WM_PROJECT_DIR ?= /usr/share/openfoam

.PHONY: all setup test test-all bench golden clean-runs demo

all: demo

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $@

test: $(STAMP)
	$(PY) -m pytest -q

test-all: $(STAMP)
	$(PY) -m pytest -q -m ''

# make bench BENCH_ARGS="--compare mps.ppe_solver=pcg_jacobi,amg --cases cyl2d,tank --t-sim 1" (issue 12)
BENCH_ARGS ?=
bench: $(STAMP)
	$(PY) -m mps.bench $(BENCH_ARGS)

golden: $(STAMP)
	$(PY) -m tests.mps.golden regenerate

-include mk/*.mk
