"""scripts/wall_gap.py (issue 11, session 14): the dry-wall gap statistic on hand-made snapshots, on a tank at rest,
and its bad input."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("wall_gap", ROOT / "scripts" / "wall_gap.py")
wg = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(wg)

L0 = 0.01


def _snapshot(gap: float, dry: int):
    """A vertical left wall at x = -0.2 (z = -0.05 .. 0.05 every l0) and a fluid column at x = -0.2 + gap l0 whose top
    is at z = 0.08: every wall particle has fluid beside it and above it."""
    zw = np.arange(-0.05, 0.0501, L0)
    wall = np.c_[np.full_like(zw, -0.2), np.zeros_like(zw), zw]
    zf = np.arange(-0.05, 0.0801, L0)
    fluid = np.c_[np.full_like(zf, -0.2 + gap * L0), np.zeros_like(zf), zf]
    pos = np.vstack([wall, fluid])
    ptype = np.r_[np.ones(len(zw), int), np.zeros(len(zf), int)]
    surf = np.zeros(len(pos), int)
    surf[:dry] = 1  # the lowest `dry` wall particles flagged dry
    return pos, ptype, surf, len(zw)


def test_counts_dry_candidates_and_their_distance():
    pos, ptype, surf, nw = _snapshot(gap=1.0, dry=3)
    cand, dry, dist = wg.gap_sample(pos, ptype, surf, x_tank=0.0, l0=L0)
    assert cand == nw and dry == 3
    assert dist == pytest.approx([1.0] * nw)


def test_a_gap_beyond_the_search_radius_is_not_a_candidate():
    pos, ptype, surf, _ = _snapshot(gap=3.0, dry=0)
    assert wg.gap_sample(pos, ptype, surf, 0.0, L0)[0] == 0


def test_fluid_only_below_is_not_a_candidate():
    """The wall particle above the liquid's top (the still level's dry wall) is not counted."""
    pos, ptype, surf, nw = _snapshot(gap=1.0, dry=0)
    keep = ~((ptype == 0) & (pos[:, 2] > -0.005))  # fluid only up to z = -0.01
    cand, _, _ = wg.gap_sample(pos[keep], ptype[keep], surf[keep], 0.0, L0)
    assert cand == 4  # the wall particles at z = -0.05 .. -0.02 have fluid more than l0/2 above them


def test_at_rest_no_wall_stands_dry_beside_the_liquid():
    """The 2D cylinder at rest, 20 mm, 0.2 s: the liquid does not stand off its walls."""
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "wall_gap.py"), "--case", "hydrostatic_cylinder",
                        "--dx", "0.02", "--t-end", "0.2", "--t0", "0.1", "--every", "0.02",
                        "--set", "mps.scheme=corrected_ops_n05_c40"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["candidates"] > 20
    assert out["dry_fraction"] == 0.0
    assert 0.8 < out["nearest_fluid_mean_l0"] < 1.2


def test_bad_window_is_refused():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "wall_gap.py"), "--t0", "5", "--t-end", "4"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "--t0 5.0" in r.stderr
