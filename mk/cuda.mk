# CUDA backend of the MPS solver (issue 3).
#   make bench-gpu     speed of the CUDA backend by stage for cylinder_sway at l0 = 0.02, 0.015, 0.01 m,
#                      with CPU figures from the same run; needs an NVIDIA GPU (stops with the reason
#                      otherwise).  Variables: GPU_STEPS, CPU_STEPS, L0 (comma-separated, m).
GPU_STEPS ?= 200
CPU_STEPS ?= 10
L0        ?= 0.02,0.015,0.01

.PHONY: bench-gpu

bench-gpu: $(STAMP)
	$(PY) -m mps.bench_gpu --steps $(GPU_STEPS) --cpu-steps $(CPU_STEPS) --l0 $(L0) --json runs/bench-gpu.json

# make bench-ppe     PPE solvers side by side on the same matrices (Jacobi-PCG, AMG-CG, ILU-CG, SuperLU,
#                    mps.ppe_solver = "amg" fresh and reused), then PPE_LOOP time-loop steps with each
#                    mps.ppe_solver variant: PPE_CASE=cylinder|tank PPE_T0= PPE_STEPS= PPE_LOOP= (issue 12)
PPE_CASE ?= cylinder
PPE_STEPS ?= 5
PPE_LOOP ?= 20
PPE_T0 ?= 0.5
.PHONY: bench-ppe
bench-ppe: $(STAMP)
	$(PY) -m mps.bench_ppe --case $(PPE_CASE) --t0 $(PPE_T0) --steps $(PPE_STEPS) --loop $(PPE_LOOP) --json runs/bench-ppe-$(PPE_CASE).json
