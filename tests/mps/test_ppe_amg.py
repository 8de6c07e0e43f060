"""mps.ppe_solver = "amg" (issue 12, item 2): CG preconditioned by a reused smoothed-aggregation
AMG hierarchy reaches the same tolerance on the same systems, and the run's loads agree with
Jacobi-PCG's to the solver tolerance.  (Resume byte-identity with AMG:
tests/robustness/test_mps_restart.py; the speed: make bench-ppe, BENCHMARKS.md.)"""
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from mps.backends import cpu_kernels as K
from mps.bench_ppe import capture, to_csr
from mps.config import ConfigError
from mps.run import Simulation, resolve_config


@pytest.fixture(scope="module")
def system():
    sim, systems = capture("cylinder", 0.1, 1, over={"mps": {"dx": 0.02}})
    return sim, systems[0]


def test_csr_with_diagonal_is_the_ppe_matrix(system):
    _, (diag, vals, ptr, idx, b, x0) = system
    ip, ind, dat = K.csr_with_diagonal(diag, vals, ptr, idx)
    A = sp.csr_matrix((dat, ind, ip), shape=(len(diag),) * 2)
    ref = to_csr(diag, vals, ptr, idx)
    assert A.nnz == ref.nnz and abs(A - ref).max() == 0.0


def test_compact_and_serial_jacobi_pcg_give_the_same_bits(system):
    """Issue 12: the backend solves on the matrix without explicit zeros (compact_rows), serially
    below SERIAL_PCG_BELOW unknowns or on one thread; every combination must give pcg's bits."""
    _, (diag, vals, ptr, idx, b, x0) = system
    ref = x0.copy()
    it0, res0 = K.pcg(diag, vals, ptr, idx, b, ref, 1e-8, 500)
    cv, cp, ci = np.empty_like(vals), np.empty_like(ptr), np.empty_like(idx)
    m = K.compact_rows(vals, ptr, idx, cv, cp, ci)
    assert 0 < m < np.count_nonzero(vals) + 1 and m == np.count_nonzero(vals)
    for solver, args in ((K.pcg, (diag, cv, cp, ci)), (K.pcg_serial, (diag, cv, cp, ci)),
                         (K.pcg_serial, (diag, vals, ptr, idx))):
        x = x0.copy()
        it, res = solver(*args, b, x, 1e-8, 500)
        assert (it, res) == (it0, res0) and np.array_equal(x, ref)
    assert it0 > 5 and res0 <= 1e-8


def test_amg_cg_reaches_the_tolerance_of_the_true_residual(system):
    sim, (diag, vals, ptr, idx, b, x0) = system
    be = sim.backend
    be._amg_setup(sim.state, diag, vals, ptr, idx)
    A = to_csr(diag, vals, ptr, idx)
    x = x0.copy()
    it, res = K.pcg_preconditioned(diag, vals, ptr, idx, b, x, 1e-8, 500, sim.state.amg)
    assert res <= 1e-8 and 0 < it < 30
    assert np.linalg.norm(b - A @ x) / np.linalg.norm(b) <= 2e-8  # recursive vs true residual
    x_ref = sp.linalg.spsolve(A.tocsc(), b)
    assert np.max(np.abs(x - x_ref)) <= 1e-6 * np.max(np.abs(x_ref))


def test_amg_run_gives_the_jacobi_run_loads():
    """0.3 s at 1.2 Hz, dx = 2 cm, hierarchy reused 5 solves (the default): the forces differ by the PPE
    tolerance's share (rtol 1e-8), far below the force's 1 N resolution."""
    out = {}
    for solver in ("pcg_jacobi", "amg"):
        cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.02, "ppe_solver": solver},
                                                   "time": {"t_end": 0.3, "output_interval": 0.0}}])
        out[solver] = Simulation(cfg).run(None, progress=False)
    fa, fj = out["amg"].forces, out["pcg_jacobi"].forces
    assert fa.shape == fj.shape
    assert np.max(np.abs(fa - fj)) <= 1e-5 * np.max(np.abs(fj)), np.max(np.abs(fa - fj))
    assert out["amg"].summary["ppe_iterations_mean"] < 0.5 * out["pcg_jacobi"].summary["ppe_iterations_mean"]


def test_bad_solver_options_name_the_key():
    with pytest.raises(ConfigError, match=r"mps\.ppe_solver"):
        resolve_config("cylinder_sway_2d", [{"mps": {"ppe_solver": "ilu"}}])
    with pytest.raises(ConfigError, match=r"mps\.amg_reuse .*>= 1"):
        resolve_config("cylinder_sway_2d", [{"mps": {"ppe_solver": "amg", "amg_reuse": 0}}])


@pytest.mark.parametrize("solver", ["amg", "pcg_ssor", "pcg_sym"])
def test_cuda_backend_refuses_the_cpu_solvers_with_one_line(tmp_path, solver):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "mps", "run", "cylinder_sway_2d", "--dx", "0.03", "--t-end", "0.01",
                        "--set", f'mps.ppe_solver="{solver}"', "--backend", "cuda", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120,
                       env={**os.environ, "NUMBA_ENABLE_CUDASIM": "1", "NUMBA_NUM_THREADS": "1"})
    if "cuda backend unavailable" in p.stderr:
        pytest.skip(p.stderr.strip())
    assert p.returncode == 2, p.stderr
    (line,) = p.stderr.strip().splitlines()
    assert f"mps.ppe_solver = '{solver}'" in line and "pcg_jacobi" in line
    assert not out.exists()
