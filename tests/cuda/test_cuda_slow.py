"""Slow tier of the CUDA checks (``make test-all``; deselected by default): the 3D case through the
whole step (solve, finish, correct, force; the default run stops it at assemble_ppe) and the
one-step runs of every registered case (the default run does two).  Simulator where no GPU is found."""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest

from .test_cuda_backend import ROOT, _env, _force_tol, _gpu_present, check_divergence, check_full_step

pytestmark = [pytest.mark.cuda, pytest.mark.slow]


@pytest.fixture(scope="module")
def simulator():
    if importlib.util.find_spec("numba_cuda") is None:
        pytest.skip("numba-cuda is not installed (pip install 'numba-cuda[cu13]')")
    return not _gpu_present()


def _child(what, out, simulator, *extra):
    p = subprocess.run([sys.executable, "-m", "tests.cuda.sim_checks", what, str(out), *extra], cwd=ROOT,
                       env=_env(simulator), capture_output=True, text=True, timeout=3600)
    assert p.returncode == 0, f"python -m tests.cuda.sim_checks {what} failed:\n{(p.stdout + p.stderr)[-4000:]}"
    return json.loads(out.read_text())


def test_3d_full_step_agrees(simulator, tmp_path):
    r = _child("stages3d", tmp_path / "s3.json", simulator)["3d"]
    assert r["neighbour_sets_equal"] and r["neighbour_rows_same_order"], r
    check_full_step(r, simulator)
    check_divergence(r["divergence"])


def test_every_case_one_step_writes_the_same_files(simulator, tmp_path):
    r = _child("runs", tmp_path / "runs.json", simulator, "--all")
    assert set(r["registered"]) <= {k.split("/")[0] for k in r["cases"]}, r["cases"].keys()
    for name, v in r["cases"].items():
        cpu, gpu = v["cpu"], v["cuda"]
        assert gpu["status"] == "completed" and gpu["steps"] == cpu["steps"] >= 1, (name, gpu)
        assert gpu["files"] == cpu["files"] and gpu["csv_headers"] == cpu["csv_headers"], name
        assert gpu["summary_keys"] == cpu["summary_keys"], name
        assert v["force_rel"] <= _force_tol(name, simulator), (name, v["force_rel"])
