# Issue 11's free-decay table (scripts/damping_table.py): damping, frequency error, amplitude and
# noise of the MPS schemes on the cylinder and the standing wave; finished rows are reused.
#   make damping [DAMPING_TESTS="cyl:0.02 cyl:0.01 cyl:0.01:0.003 wave:50:0.05"] [DAMPING_SCHEMES="paper corrected_ops"]
DAMPING_TESTS   ?= cyl:0.02 cyl:0.01:0.003 wave:25:0.05 wave:25:0.02 re250:25
DAMPING_SCHEMES ?= paper_collision corrected_ops corrected_ops_n05_k03_c40_divoc_coll09

.PHONY: damping

damping: $(STAMP)
	$(PY) scripts/damping_table.py --tests $(DAMPING_TESTS) --schemes $(DAMPING_SCHEMES) --out $(or $(REPORTS),reports)/damping --benchmarks BENCHMARKS.md
