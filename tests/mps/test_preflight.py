"""Size, memory and time estimate before the particles are built; refusal of runs that cannot fit
(issue 12, item 4)."""
import json
import os
import subprocess
import sys

import pytest

from mps import preflight
from mps.config import ConfigError
from mps.run import build_particles, particle_counts, resolve_config

ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


@pytest.mark.parametrize("case, over", [
    ("cylinder_sway_2d", {"mps": {"dx": 0.01}}),
    ("cylinder_sway_2d", {"mps": {"dx": 0.0037}}),
    ("hydrostatic_cylinder", {"tank": {"fill": 0.3}}),
    ("cylinder_sway", {"mps": {"dx": 0.03}}),
    ("box_sway", {}),
    ("box_sway", {"mps": {"dim": 3, "dx": 0.02}}),
    ("dam_break", {}),
    ("standing_wave", {}),
])
def test_particle_estimate_matches_the_built_layout(case, over):
    cfg = resolve_config(case, [over, {"initial": {"relax_iterations": 0}}])
    est = preflight.estimate(cfg)
    got = particle_counts(build_particles(cfg)[0])
    assert abs(est.fluid - got["fluid"]) <= 0.03 * got["fluid"], (est.fluid, got)
    assert abs(est.wall - (got["wall"] + got["dummy"])) <= 0.03 * (got["wall"] + got["dummy"]), (est.wall, got)
    assert est.steps == int(cfg.time.t_end / cfg.dt + 1e-9)  # the loop's step count
    assert est.memory_bytes > preflight.BASE_BYTES and est.wall_time_s > 0


def _run(*args, tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "mps", "run", *args, "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=60, env=ENV)
    return p, out


def test_typo_dx_is_refused_before_building_particles(tmp_path):
    """The issue's new user: --dx 0.0001 for the 2D cylinder (8.7 million particles, 2 million steps)."""
    p, out = _run("cylinder_sway_2d", "--dx", "0.0001", tmp_path=tmp_path)
    assert p.returncode == 2, p.stderr
    (line,) = p.stderr.strip().splitlines()
    for w in ("mps.dx = 0.0001", "8,7", "years", "mps.max_estimated_hours"):
        assert w in line, (w, line)
    assert "estimate: 8,7" in p.stdout
    assert not out.exists()


def test_run_that_cannot_fit_in_memory_is_refused(tmp_path):
    p, out = _run("cylinder_sway", "--dx", "0.0005", tmp_path=tmp_path)  # 3D: ~7e8 particles, terabytes
    assert p.returncode == 2, p.stderr
    (line,) = p.stderr.strip().splitlines()
    for w in ("mps.dx = 0.0005", "memory", "TiB", "available"):
        assert w in line, (w, line)
    assert not out.exists()


def test_time_limit_can_be_lifted_but_memory_cannot():
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.0001, "max_estimated_hours": 0}}])
    est = preflight.estimate(cfg)
    preflight.check(cfg, est)  # no time limit, and 12 GiB is taken to fit when 1 TiB is available...
    tight = preflight.Estimate(**{**est.__dict__, "available_bytes": 1e9})
    with pytest.raises(ConfigError, match=r"^mps.dx = 0.0001 m: .* memory .* only 0.93 GiB available"):
        preflight.check(cfg, tight)  # ...and refused when 1 GB is


def test_a_run_prints_its_estimate_before_the_first_step(tmp_path):
    p, out = _run("hydrostatic_cylinder", "--dx", "0.047", "--t-end", "0.01", tmp_path=tmp_path)
    assert p.returncode == 0, p.stderr
    first = p.stdout.splitlines()[0]
    assert first.startswith("mps: estimate: ") and "GiB" in first and "particle-steps/s" in first, first
    n = json.loads((out / "summary.json").read_text())["particles"]["total"]
    assert f"{n:,} particles" in first or abs(int(first.split()[2].replace(",", "")) - n) <= 0.03 * n, first
