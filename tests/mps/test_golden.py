"""Regression against the golden file of a coarse 2D run at 1.2 Hz (see golden.py).

The flow is violent (roof impacts), so round-off differences grow.  On one machine the run is
bit-identical for any thread count (reductions are summed in a fixed order; see
test_runs_are_bit_identical_across_thread_counts), but another CPU or compiler may round
differently, and an earlier version whose dot products depended on the thread count differed by
up to ~400 N in single impact peaks after 1.5 s while the RMS differed by 0.6 %.  So: the first
0.5 s are compared pointwise, the whole 2 s through the RMS of Fx (within 2 %, ~3x that 0.6 %) and
the mean of Fz (1 %: the lattice water deficit before 2bb0ca1 was 4 % of the weight).  The header of
the golden file names the commit and the command that made it.
"""
import os
import re
import subprocess
import sys

import numpy as np

from .golden import EVERY, GOLDEN, simulate


def test_golden_coarse_2d_1p2hz():
    g = np.loadtxt(GOLDEN, delimiter=",")
    t, f = simulate()
    t, f = t[EVERY - 1::EVERY], f[EVERY - 1::EVERY]
    assert len(t) == len(g)
    np.testing.assert_allclose(t, g[:, 0], rtol=1e-12)
    early = t <= 0.5
    scale = np.abs(g[early, 1]).max()
    np.testing.assert_allclose(f[early, 0], g[early, 1], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(f[early, 2], g[early, 3], rtol=0, atol=1e-6 * np.abs(g[early, 3]).max())
    late = t > 0.1
    rms, rms_g = f[late, 0].std(), g[late, 1].std()
    assert abs(rms / rms_g - 1) < 0.02, (rms, rms_g)
    assert abs(f[late, 2].mean() / g[late, 3].mean() - 1) < 0.01


def test_golden_header_names_commit_and_command():
    head = [ln for ln in GOLDEN.read_text().splitlines() if ln.startswith("#")]
    assert len(head) == 2 and head[0].startswith("# t,Fx,Fy,Fz"), head
    assert re.fullmatch(r"# made at commit [0-9a-f]{12}(\+dirty)? by `python -m tests\.mps\.golden regenerate`.*",
                        head[1]), head[1]


def test_runs_are_bit_identical_across_thread_counts(tmp_path):
    outs = []
    for n in ("1", "2"):
        out = tmp_path / f"t{n}"
        subprocess.run([sys.executable, "-m", "mps", "run", "cylinder_sway_2d", "--dx", "0.03", "--t-end", "0.3",
                        "--set", "time.output_interval=0", "--out", str(out), "--quiet"], check=True,
                       env={**os.environ, "NUMBA_NUM_THREADS": n}, capture_output=True, timeout=300)
        outs.append((out / "forces.csv").read_bytes())
    assert outs[0] == outs[1]
