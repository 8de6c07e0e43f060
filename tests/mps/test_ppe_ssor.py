"""mps.ppe_solver = "pcg_ssor" (issue 12, item 2): CG preconditioned by SSOR in Eisenstat's form.

Checked against what it must be, not against itself: on the captured PPE systems of a swaying
cylinder (2D and 3D) it stops at the true residual |b - A x| <= rtol |b| (recomputed here with scipy),
lands on the direct solution, keeps the Dirichlet/identity rows, needs fewer iterations than
Jacobi-PCG, and a run with it gives Jacobi-PCG's loads to the solver tolerance, the same bits on any
thread count.  (The speed: make bench-ppe, make bench, BENCHMARKS.md; the CUDA backend's refusal:
tests/mps/test_ppe_amg.py.)"""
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
def systems():
    _, s2 = capture("cylinder", 0.1, 1, over={"mps": {"dx": 0.02}})
    _, s3 = capture("cylinder", 0.02, 1, over={"mps": {"dx": 0.04, "dim": 3}, "tank": {"length": 0.4}})
    return {"2d": s2[0], "3d": s3[0]}


def test_split_triangles_is_the_off_diagonal_part():
    rng = np.random.default_rng(3)
    n = 30
    ptr = np.arange(0, 5 * n + 1, 5, dtype=np.int64)
    idx = rng.integers(0, n, 5 * n).astype(np.int64)
    vals = rng.normal(size=5 * n)
    vals[::7] = 0.0
    lp, up = np.empty(n + 1, np.int64), np.empty(n + 1, np.int64)
    li, ui = np.empty(5 * n, np.int64), np.empty(5 * n, np.int64)
    lv, uv = np.empty(5 * n), np.empty(5 * n)
    K.split_triangles(vals, ptr, idx, lp, li, lv, up, ui, uv)
    full = np.zeros((n, n))
    for i in range(n):
        for k in range(ptr[i], ptr[i + 1]):
            full[i, idx[k]] += vals[k]
    low = sp.csr_matrix((lv[:lp[-1]], li[:lp[-1]], lp), shape=(n, n)).toarray()
    upp = sp.csr_matrix((uv[:up[-1]], ui[:up[-1]], up), shape=(n, n)).toarray()
    assert np.allclose(low, np.tril(full, -1), rtol=0, atol=1e-15)
    assert np.allclose(upp, np.triu(full), rtol=0, atol=1e-15)  # j == i never occurs in a neighbour list
    assert lp[-1] + up[-1] == np.count_nonzero(vals)


def test_split_triangles_ordered_is_the_renumbered_matrix():
    """Row r of the ordered split is particle order[r], with its neighbours renumbered by rank."""
    rng = np.random.default_rng(5)
    n = 30
    ptr = np.arange(0, 5 * n + 1, 5, dtype=np.int64)
    idx = np.array([rng.choice(np.delete(np.arange(n), i), 5, replace=False) for i in range(n)]).ravel().astype(np.int32)
    vals = rng.normal(size=5 * n)
    vals[::7] = 0.0
    order = rng.permutation(n)
    rank = np.empty_like(order)
    rank[order] = np.arange(n)
    lp, up = np.empty(n + 1, np.int64), np.empty(n + 1, np.int64)
    li, ui = np.empty(5 * n, np.int32), np.empty(5 * n, np.int32)
    lv, uv = np.empty(5 * n), np.empty(5 * n)
    K.split_triangles_ordered(vals, ptr, idx, order, rank, lp, li, lv, up, ui, uv)
    full = np.zeros((n, n))
    for i in range(n):
        for k in range(ptr[i], ptr[i + 1]):
            full[i, idx[k]] += vals[k]
    renumbered = full[order][:, order]  # P A P^T
    low = sp.csr_matrix((lv[:lp[-1]], li[:lp[-1]], lp), shape=(n, n)).toarray()
    upp = sp.csr_matrix((uv[:up[-1]], ui[:up[-1]], up), shape=(n, n)).toarray()
    assert np.array_equal(low, np.tril(renumbered, -1)) and np.array_equal(upp, np.triu(renumbered, 1))
    assert lp[-1] + up[-1] == np.count_nonzero(vals)


def test_ordered_ssor_solves_the_original_system(systems):
    """The backend's use: the system renumbered along x, solved, and the solution put back in particle order."""
    diag, vals, ptr, idx, b, x0 = systems["2d"]
    A = to_csr(diag, vals, ptr, idx)
    order = np.argsort(np.random.default_rng(1).random(diag.shape[0]), kind="stable")  # any order will do
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    n, nnz = diag.shape[0], vals.shape[0]
    bufs = (np.empty(n + 1, np.int64), np.empty(nnz, idx.dtype), np.empty(nnz), np.empty(n + 1, np.int64),
            np.empty(nnz, idx.dtype), np.empty(nnz))
    K.split_triangles_ordered(vals, ptr, idx, order, rank, *bufs)
    xo = x0[order]
    it, res = K.pcg_ssor_split(diag[order], *bufs, b[order], xo, 1e-8, 500, 1.5)
    x = np.empty_like(x0)
    x[order] = xo
    assert it > 0 and res <= 1e-8
    assert np.linalg.norm(b - A @ x) / np.linalg.norm(b) == pytest.approx(res, rel=1e-3, abs=1e-14)
    x_ref = sp.linalg.spsolve(A.tocsc(), b)
    assert np.max(np.abs(x - x_ref)) <= 1e-6 * np.max(np.abs(x_ref))


@pytest.mark.parametrize("dim", ["2d", "3d"])
@pytest.mark.parametrize("omega", [1.0, 1.5, 1.9])
def test_ssor_cg_reaches_the_tolerance_of_the_true_residual(systems, dim, omega):
    diag, vals, ptr, idx, b, x0 = systems[dim]
    A = to_csr(diag, vals, ptr, idx)
    x = x0.copy()
    ident = diag == 1.0
    x[ident] = b[ident]
    it, res = K.pcg_ssor(diag, vals, ptr, idx, b, x, 1e-8, 500, omega)
    true = np.linalg.norm(b - A @ x) / np.linalg.norm(b)
    assert res <= 1e-8 and abs(true - res) <= 1e-3 * res + 1e-14, (res, true)  # the reported residual is the true one
    x_ref = sp.linalg.spsolve(A.tocsc(), b)
    assert np.max(np.abs(x - x_ref)) <= 1e-6 * np.max(np.abs(x_ref))
    assert np.array_equal(x[ident], b[ident])  # Dirichlet and dummy rows keep their values
    xj = x0.copy()
    xj[ident] = b[ident]
    itj, _ = K.pcg_serial(diag, vals, ptr, idx, b, xj, 1e-8, 500)
    assert 0 < it < itj, (it, itj)


def test_ssor_cg_stops_at_the_limit_and_on_a_zero_right_hand_side(systems):
    diag, vals, ptr, idx, b, x0 = systems["2d"]
    x = x0.copy()
    it, res = K.pcg_ssor(diag, vals, ptr, idx, b, x, 1e-14, 3, 1.5)
    A = to_csr(diag, vals, ptr, idx)
    assert it == 3 and res > 1e-14
    assert res == pytest.approx(np.linalg.norm(b - A @ x) / np.linalg.norm(b), rel=1e-6)
    z = x0.copy() + 1.0
    assert K.pcg_ssor(diag, vals, ptr, idx, np.zeros_like(b), z, 1e-8, 50, 1.5) == (0, 0.0) and not z.any()


def test_ssor_run_gives_the_jacobi_run_loads():
    """0.3 s at 1.2 Hz, dx = 2 cm: the forces differ by the PPE tolerance's share (rtol 1e-8)."""
    out = {}
    for solver in ("pcg_jacobi", "pcg_ssor"):
        cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.02, "ppe_solver": solver},
                                                   "time": {"t_end": 0.3, "output_interval": 0.0}}])
        out[solver] = Simulation(cfg).run(None, progress=False)
    fs, fj = out["pcg_ssor"].forces, out["pcg_jacobi"].forces
    assert fs.shape == fj.shape
    assert np.max(np.abs(fs - fj)) <= 1e-5 * np.max(np.abs(fj)), np.max(np.abs(fs - fj))
    assert out["pcg_ssor"].summary["ppe_iterations_mean"] < 0.6 * out["pcg_jacobi"].summary["ppe_iterations_mean"]


def test_ssor_runs_are_bit_identical_across_thread_counts(tmp_path):
    outs = []
    for n in ("1", "2"):
        out = tmp_path / f"t{n}"
        subprocess.run([sys.executable, "-m", "mps", "run", "cylinder_sway_2d", "--dx", "0.03", "--t-end", "0.2",
                        "--set", "time.output_interval=0", "--set", 'mps.ppe_solver="pcg_ssor"', "--out", str(out),
                        "--quiet"], check=True, env={**os.environ, "NUMBA_NUM_THREADS": n}, capture_output=True,
                       timeout=300)
        outs.append((out / "forces.csv").read_bytes())
    assert outs[0] == outs[1]


def test_bad_omega_names_the_key():
    for om in (0.0, 2.0, -1.0):
        with pytest.raises(ConfigError, match=r"mps\.ssor_omega .*0 < omega < 2"):
            resolve_config("cylinder_sway_2d", [{"mps": {"ppe_solver": "pcg_ssor", "ssor_omega": om}}])


def test_ssor_cg_leaves_a_nan_system_alone_as_jacobi_does(systems):
    """A NaN in the right-hand side (a NaN velocity in the source): no iteration, x as given, residual NaN,
    so the run's own checks (the neighbour list's finiteness test) stop it where they did with Jacobi-PCG."""
    diag, vals, ptr, idx, b, x0 = systems["2d"]
    bad = b.copy()
    bad[len(b) // 2] = np.nan
    for solver, extra in ((K.pcg_serial, ()), (K.pcg_ssor, (1.5,))):
        x = x0.copy()
        it, res = solver(diag, vals, ptr, idx, bad, x, 1e-8, 50, *extra)
        assert it == 0 and np.isnan(res) and np.array_equal(x, x0)
