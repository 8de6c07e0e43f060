# Validation gallery (issue 13): cases of public experiments, both solvers, one markdown page each
# under reports/validate/.  CPU-sized by default; finer runs with the variables below.
#   make validate [VALIDATE_DX=0.02] [VALIDATE_H=0.02] [VALIDATE_T_END=4] [VALIDATE_SOLVERS=mps,foam] [VALIDATE_ARGS=--reuse]
VALIDATE_DX      ?= 0.02
VALIDATE_H       ?= 0.02
VALIDATE_T_END   ?= 4
VALIDATE_SOLVERS ?= mps,foam

.PHONY: validate

validate: $(STAMP)
	NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) scripts/validate_faltinsen.py --solver $(VALIDATE_SOLVERS) \
	  --dx $(VALIDATE_DX) --cell-size $(VALIDATE_H) --t-end $(VALIDATE_T_END) \
	  --out runs/validate --report $(or $(REPORTS),reports)/validate/faltinsen_2000.md $(VALIDATE_ARGS)
