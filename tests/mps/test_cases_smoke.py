"""Every registered case, 2D and 3D, runs a few steps at a coarse spacing and writes its run
folder (config, provenance, forces, diagnostics, summary, a VTU snapshot readable by meshio)."""
import csv
import json

import meshio
import pytest

from mps.cases import REGISTRY
from mps.run import resolve_config, run_case

COARSE = {"cylinder_sway": 0.047, "cylinder_sway_2d": 0.03, "hydrostatic_cylinder": 0.03, "box_sway": 0.05,
          "dam_break": 0.02, "standing_wave": 0.03, "faltinsen_2000": 0.05,
          "akyildiz_2006": 0.05}


@pytest.mark.parametrize("name", list(REGISTRY))
@pytest.mark.parametrize("dim", [2, 3])
def test_case_runs_and_writes_its_folder(name, dim, tmp_path):
    cfg = resolve_config(name, [{"mps": {"dx": COARSE[name], "dim": dim}, "time": {"t_end": 0.02, "output_interval": 0.01}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    d = res.run_dir
    for f in ("config.toml", "provenance.json", "forces.csv", "diagnostics.csv", "summary.json", "snapshots.pvd"):
        assert (d / f).is_file(), f
    rows = list(csv.reader(open(d / "forces.csv")))
    assert rows[0] == ["t", "x_tank", "Fx", "Fy", "Fz"]
    assert len(rows) == res.summary["steps"] + 1 and res.summary["status"] == "completed"
    summary = json.loads((d / "summary.json").read_text())
    assert summary["particles"]["fluid"] > 0 and summary["dim"] == dim
    m = meshio.read(sorted((d / "snapshots").glob("*.vtu"))[-1])
    assert m.points.shape[0] == summary["particles"]["total"]
    for a in ("velocity", "pressure", "number_density", "type", "surface"):
        assert a in m.point_data


def test_stop_time_holds_the_tank_still(tmp_path):
    """motion.stop_time = 0.1 s at 2 Hz: the tank stops at its crest t_s = 0.125 s and the walls stay
    at x = A from then on (x_tank in forces.csv is the walls' displacement)."""
    import numpy as np

    from mps.config import ConfigError
    from mps.physics.motion import stop_instant

    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "motion": {"frequency": 2.0, "stop_time": 0.1},
                                               "time": {"t_end": 0.2, "output_interval": 0.0}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    d = np.loadtxt(res.run_dir / "forces.csv", delimiter=",", skiprows=1)
    ts = stop_instant(0.1, 2.0, 0.0)
    assert ts == 0.125
    after = d[:, 0] >= ts
    assert after.sum() > 10 and np.all(d[after, 1] == cfg.motion.amplitude)
    assert np.all(np.abs(d[~after, 1]) < cfg.motion.amplitude)
    with pytest.raises(ConfigError, match="motion.stop_time"):
        resolve_config("cylinder_sway_2d", [{"motion": {"ramp_time": 1.0, "stop_time": 0.5}}])
