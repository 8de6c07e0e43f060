"""`make bench` --compare (issue 12, item 5): two variants in one invocation, one table.  Only
what it reports is checked here; the speeds themselves are BENCHMARKS.md's business."""
import json
import math

import pytest

from mps import bench
from mps.config import ConfigError
from mps.run import resolve_config


def test_compare_reports_both_variants_and_their_ratio(tmp_path, capsys):
    out = tmp_path / "b.json"
    bench.main(["--compare", "mps.dt_mode=fixed,adaptive", "--cases", "cyl2d", "--t-sim", "0.01", "--json", str(out)])
    text = capsys.readouterr().out
    assert "machine: " in text and "load average" in text
    lines = [ln for ln in text.splitlines() if ln.startswith("| cyl2d")]
    assert len(lines) == 2 and "mps.dt_mode=fixed" in lines[0] and "mps.dt_mode=adaptive" in lines[1]
    rows = json.loads(out.read_text())["rows"]
    assert [r["variant"] for r in rows] == ["mps.dt_mode=fixed", "mps.dt_mode=adaptive"]
    fixed, adaptive = rows
    dt_max = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.01, "dt_mode": "adaptive"}}]).dt_max
    assert fixed["steps"] == 20 and adaptive["steps"] == math.ceil(0.01 / dt_max)  # 0.5 ms fixed; adaptive at dt_max
    for r in rows:
        assert r["t_sim_s"] == pytest.approx(0.01) and r["particles"] == 1329
        assert r["wall_per_sim_s"] == pytest.approx(r["wall_s"] / r["t_sim_s"])
    assert f"| {fixed['wall_per_sim_s']:.2f} | 1.000 |" in lines[0]


def test_compare_rejects_an_unknown_case():
    with pytest.raises(ConfigError, match=r"--cases 'cyl4d': unknown; valid: cyl2d, tank, cyl3d"):
        bench.main(["--compare", "mps.dt_mode=fixed,adaptive", "--cases", "cyl4d", "--t-sim", "0.01"])


def test_stage_profile_can_start_late_and_times_the_shift(tmp_path, capsys):
    """--stages CASE:DX --after T: the profile starts at simulated time T (the steps before it untimed),
    through the run's own loop (here the adaptive step), and times the shift stage of a shifting scheme."""
    out = tmp_path / "s.json"
    bench.main(["--stages", "cylinder_sway_2d:0.03", "--steps", "4", "--after", "0.02", "--json", str(out),
                "--set", "mps.scheme=corrected_ops", "--set", "mps.dt_mode=adaptive"])
    text = capsys.readouterr().out
    r = json.loads(out.read_text())
    assert 0.02 <= r["t_start"] < r["t_end"] and r["steps"] == 4
    assert r["ms_per_step"]["shift"] > 0.0 and r["ppe_iterations_mean"] >= 1 and r["neighbour_builds"] >= 0
    assert f"from t = {r['t_start']:.4g} s" in text and "| shift |" in text
