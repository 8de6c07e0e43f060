# Validation gallery (issue 13): cases of public experiments, both solvers, one markdown page each
# under reports/validate/.  CPU-sized by default; finer runs with the variables below.
#   make validate [VALIDATE_DX=0.02] [VALIDATE_H=0.02] [VALIDATE_T_END=4] [VALIDATE_SOLVERS=mps,foam] [VALIDATE_ARGS=--reuse]
#                 [DAMBREAK_DX=0.004] [DAMBREAK_H=0.008] [DAMBREAK_T_END=0.4]   (dam break; comma lists run several)
#                 [LOBOVSKY_DX=0.01] [LOBOVSKY_H=0.01] [LOBOVSKY_T_END=1.3]     (Lobovsky 2014 pressures; comma lists too)
#                 [AKYILDIZ_DX=0.02] [AKYILDIZ_H=0.02] [AKYILDIZ_T_END=10]      (Akyildiz & Unal 2006 pitch; comma lists too)
VALIDATE_DX      ?= 0.02
VALIDATE_H       ?= 0.02
VALIDATE_T_END   ?= 4
VALIDATE_SOLVERS ?= mps,foam
DAMBREAK_DX      ?= 0.004
DAMBREAK_H       ?= 0.008
DAMBREAK_T_END   ?= 0.4
LOBOVSKY_DX      ?= 0.01
LOBOVSKY_H       ?= 0.01
LOBOVSKY_T_END   ?= 1.3
AKYILDIZ_DX      ?= 0.02
AKYILDIZ_H       ?= 0.02
AKYILDIZ_T_END   ?= 10

.PHONY: validate validate-faltinsen validate-dambreak validate-lobovsky validate-akyildiz

validate: validate-faltinsen validate-dambreak validate-lobovsky validate-akyildiz

validate-faltinsen: $(STAMP)
	NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) scripts/validate_faltinsen.py --solver $(VALIDATE_SOLVERS) \
	  --dx $(VALIDATE_DX) --cell-size $(VALIDATE_H) --t-end $(VALIDATE_T_END) \
	  --out runs/validate --report $(or $(REPORTS),reports)/validate/faltinsen_2000.md $(VALIDATE_ARGS)

# Martin & Moyce 1952 / Koshizuka & Oka 1996 dam break: surge front of both solvers (reports/validate/dam_break.md)
validate-dambreak: $(STAMP)
	NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) scripts/validate_dambreak.py --solver $(VALIDATE_SOLVERS) \
	  --dx $(DAMBREAK_DX) --cell-size $(DAMBREAK_H) --t-end $(DAMBREAK_T_END) \
	  --out runs/validate --report $(or $(REPORTS),reports)/validate/dam_break.md $(VALIDATE_ARGS)

# Lobovsky et al. 2014 dam break (H = 0.3 m, 2D section): far-wall pressures of both solvers at sensors 1, 3, 4
# (reports/validate/lobovsky_2014.md)
validate-lobovsky: $(STAMP)
	NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) scripts/validate_lobovsky.py --solver $(VALIDATE_SOLVERS) \
	  --dx $(LOBOVSKY_DX) --cell-size $(LOBOVSKY_H) --t-end $(LOBOVSKY_T_END) \
	  --out runs/validate --report $(or $(REPORTS),reports)/validate/lobovsky_2014.md $(VALIDATE_ARGS)

# Akyildiz & Unal 2006 pitched tank (2D section, motion table about the floor centre): wall pressures of both
# solvers at transducers 2 and 8 (reports/validate/akyildiz_2006.md)
validate-akyildiz: $(STAMP)
	NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) scripts/validate_akyildiz.py --solver $(VALIDATE_SOLVERS) \
	  --dx $(AKYILDIZ_DX) --cell-size $(AKYILDIZ_H) --t-end $(AKYILDIZ_T_END) \
	  --out runs/validate --report $(or $(REPORTS),reports)/validate/akyildiz_2006.md $(VALIDATE_ARGS)
