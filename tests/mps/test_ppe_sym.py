"""mps.ppe_solver = "pcg_sym" (issue 12, session 9): Jacobi-PCG on the PPE matrix's upper triangle.

Checked against what it must be: the upper triangle is the matrix (it is symmetric), the solve stops at
the rule of Jacobi-PCG and lands on the direct solution, takes Jacobi-PCG's iterations on the same system
(the same algorithm; only the product's summation order differs), keeps the Dirichlet/identity rows,
and a run with it gives Jacobi-PCG's loads to the solver tolerance, the same bits on any thread count.
(The speed: make bench, BENCHMARKS.md; the CUDA backend's refusal: tests/mps/test_ppe_amg.py.)"""
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from mps.backends import cpu_kernels as K
from mps.bench_ppe import capture, to_csr
from mps.run import Simulation, resolve_config


@pytest.fixture(scope="module")
def systems():
    _, s2 = capture("cylinder", 0.1, 1, over={"mps": {"dx": 0.02}})
    _, s3 = capture("cylinder", 0.02, 1, over={"mps": {"dx": 0.04, "dim": 3}, "tank": {"length": 0.4}})
    return {"2d": s2[0], "3d": s3[0]}


def _upper(vals, ptr, idx):
    n = ptr.shape[0] - 1
    u = (np.empty(n + 1, np.int64), np.empty(vals.shape[0], idx.dtype), np.empty(vals.shape[0]))
    m = K.upper_triangle(vals, ptr, idx, *u)
    return u, m


@pytest.mark.parametrize("dim", ["2d", "3d"])
def test_the_upper_triangle_is_the_whole_symmetric_matrix(systems, dim):
    diag, vals, ptr, idx, b, x0 = systems[dim]
    A = to_csr(diag, vals, ptr, idx)
    assert abs(A - A.T).max() == 0.0  # the PPE matrix is symmetric (what pcg_sym relies on)
    (uptr, uidx, uval), m = _upper(vals, ptr, idx)
    n = diag.shape[0]
    U = sp.csr_matrix((uval[:m], uidx[:m], uptr), shape=(n, n))
    assert abs(sp.diags(diag) + U + U.T - A).max() == 0.0
    assert 2 * m == np.count_nonzero(vals)


@pytest.mark.parametrize("dim", ["2d", "3d"])
def test_sym_cg_is_jacobi_cg_and_reaches_the_direct_solution(systems, dim):
    diag, vals, ptr, idx, b, x0 = systems[dim]
    A = to_csr(diag, vals, ptr, idx)
    ident = diag == 1.0
    x = x0.copy()
    x[ident] = b[ident]
    xj = x.copy()
    u, _ = _upper(vals, ptr, idx)
    it, res = K.pcg_sym(diag, *u, b, x, 1e-8, 2000)
    itj, resj = K.pcg_serial(diag, vals, ptr, idx, b, xj, 1e-8, 2000)
    assert res <= 1e-8 and it > 0
    assert abs(it - itj) <= 1, (it, itj)  # the same algorithm: only round-off separates them
    true = np.linalg.norm(b - A @ x) / np.linalg.norm(b)
    assert true <= 1.5e-8, true  # the recursive residual it stops on is the true one, to round-off
    x_ref = sp.linalg.spsolve(A.tocsc(), b)
    assert np.max(np.abs(x - x_ref)) <= 1e-6 * np.max(np.abs(x_ref))
    assert np.max(np.abs(x - xj)) <= 1e-6 * np.max(np.abs(xj))
    assert np.array_equal(x[ident], b[ident])  # Dirichlet and dummy rows keep their values


def test_sym_cg_stops_at_the_limit_on_a_zero_right_hand_side_and_on_nan(systems):
    diag, vals, ptr, idx, b, x0 = systems["2d"]
    u, _ = _upper(vals, ptr, idx)
    x = x0.copy()
    it, res = K.pcg_sym(diag, *u, b, x, 1e-14, 3)
    assert it == 3 and res > 1e-14
    z = x0.copy() + 1.0
    assert K.pcg_sym(diag, *u, np.zeros_like(b), z, 1e-8, 50) == (0, 0.0) and not z.any()
    bad = b.copy()
    bad[len(b) // 2] = np.nan
    x = x0.copy()
    it, res = K.pcg_sym(diag, *u, bad, x, 1e-8, 50)
    assert it == 0 and np.isnan(res) and np.array_equal(x, x0)  # as Jacobi-PCG: the run's own checks stop it


def test_sym_run_gives_the_jacobi_run_loads_in_3d():
    """3D, dx = 4 cm, a 0.4 m long tank, 0.1 s at 1.2 Hz: the forces differ by the PPE tolerance's share."""
    out = {}
    for solver in ("pcg_jacobi", "pcg_sym"):
        cfg = resolve_config("cylinder_sway", [{"mps": {"dx": 0.04, "ppe_solver": solver}, "tank": {"length": 0.4},
                                               "motion": {"frequency": 1.2}, "time": {"t_end": 0.1, "output_interval": 0.0}}])
        out[solver] = Simulation(cfg).run(None, progress=False)
    fs, fj = out["pcg_sym"].forces, out["pcg_jacobi"].forces
    assert fs.shape == fj.shape
    assert np.max(np.abs(fs - fj)) <= 1e-5 * np.max(np.abs(fj)), np.max(np.abs(fs - fj))
    assert out["pcg_sym"].summary["ppe_solver"] == "pcg_sym"


def test_auto_is_sym_in_3d_and_ssor_in_2d():
    for case, over, want in (("cylinder_sway", {"mps": {"dx": 0.04}, "tank": {"length": 0.4}}, "pcg_sym"),
                             ("cylinder_sway_2d", {"mps": {"dx": 0.04}}, "pcg_ssor")):
        cfg = resolve_config(case, [over, {"time": {"t_end": 0.005, "output_interval": 0.0}}])
        assert Simulation(cfg).run(None, progress=False).summary["ppe_solver"] == want


def test_sym_runs_are_bit_identical_across_thread_counts(tmp_path):
    outs = []
    for n in ("1", "2"):
        out = tmp_path / f"t{n}"
        subprocess.run([sys.executable, "-m", "mps", "run", "cylinder_sway", "--dx", "0.05", "--t-end", "0.05",
                        "--set", "tank.length=0.3", "--set", "time.output_interval=0", "--out", str(out), "--quiet"],
                       check=True, env={**os.environ, "NUMBA_NUM_THREADS": n}, capture_output=True, timeout=300)
        outs.append((out / "forces.csv").read_bytes())
    assert outs[0] == outs[1]
