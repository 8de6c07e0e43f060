# The judge's targets (compare/).  Every recipe is one `python -m compare` command; the presets
# (case, particle spacing, cell size, simulated time per RES) live in data/resolutions.toml.
#   make demo                      laptop-sized end-to-end demonstration (the default `make`)
#   make f1.0 ... make f1.4        MPS + OpenFOAM at that frequency, compare, report
#   make sweep                     all five frequencies and the frequency-response report
#   make convergence F=1.2         three resolutions per solver: observed order and GCI
#   make report                    rebuild the reports from the finished runs of runs/$(RES)
#   make theory                    linear theory of the paper's tank, with its convergence table
#   make free-decay                natural frequency and damping of both solvers (DX=, FOAM_RES=)
# Variables: RES=coarse|medium|paper (default coarse), BACKEND=cpu|cuda, NP= OpenFOAM processes.
FREQS  := 1.0 1.1 1.2 1.3 1.4
F      ?= 1.2
RUNS   ?= runs
REPORTS ?= reports

.PHONY: demo sweep convergence report theory free-decay $(addprefix f,$(FREQS))

demo: $(STAMP)
	$(PY) -m compare run --res demo --backend $(BACKEND) --np $(NP) --root $(RUNS) --report $(REPORTS)/demo

$(addprefix f,$(FREQS)): f%: $(STAMP)
	$(PY) -m compare run --freq $* --res $(RES) --backend $(BACKEND) --np $(NP) --root $(RUNS) --report $(REPORTS)/$(RES)

sweep: $(STAMP)
	$(PY) -m compare run --freq $(FREQS) --res $(RES) --backend $(BACKEND) --np $(NP) --root $(RUNS) --report $(REPORTS)/$(RES)

convergence: $(STAMP)
	$(PY) -m compare run --study --freq $(F) --backend $(BACKEND) --np $(NP) --root $(RUNS) --report $(REPORTS)/convergence-f$(F)

report: $(STAMP)
	$(PY) -m compare report --runs $(RUNS)/$(RES) --out $(REPORTS)/$(RES) --config data/case_paper.toml

theory: $(STAMP)
	$(PY) -m compare theory --config data/case_paper.toml --freq $(FREQS) --convergence

# Free decay: 1.0 Hz sway with a 0.5 s ramp, the tank stops at its crest at 2.25 s, free sloshing to
# 8 s; a finished run (summary.json status completed) is reused.
DX       ?= 0.01
FOAM_RES ?= coarse
FD       := $(RUNS)/free-decay
FD_MOTION := --freq 1.0 --t-end 8
free-decay: $(STAMP)
	@mkdir -p $(FD)
	@printf 'case = "cylinder_sway_2d"\n[motion]\nramp_time = 0.5\nstop_time = 2.0\n' > $(FD)/free-decay.toml
	grep -qs '"status": "completed"' $(FD)/mps-dx$(DX)/summary.json || $(PY) -m mps run cylinder_sway_2d --dx $(DX) \
	  $(FD_MOTION) --set motion.ramp_time=0.5 --set motion.stop_time=2.0 --set time.output_interval=0.5 \
	  --backend $(BACKEND) --out $(FD)/mps-dx$(DX) --force
	grep -qs '"status": "completed"' $(FD)/foam-$(FOAM_RES)/summary.json || $(PY) -m foam_cases run \
	  --config $(FD)/free-decay.toml --res $(FOAM_RES) $(FD_MOTION) --np $(NP) --out $(FD)/foam-$(FOAM_RES) --force
	$(PY) -m compare free-decay --runs $(FD)/mps-dx$(DX) $(FD)/foam-$(FOAM_RES)
