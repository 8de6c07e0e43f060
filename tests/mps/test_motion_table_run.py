"""An MPS run driven by a motion table (issue 13 part 1): the table of A cos(omega t) (= the sine with
phase pi/2, a start at rest at a crest) moves the walls like the formula does."""
import math

import numpy as np

from mps.run import resolve_config, run_case
from sloshcase import motion as sm

A, F = 0.015, 1.2
W = 2 * math.pi * F


def test_mps_run_with_a_table_follows_the_sine(tmp_path):
    h, t_end = 0.005, 0.3
    t = np.round(np.arange(0.0, t_end + 0.5 * h, h), 12)
    table = tmp_path / "crest.csv"
    table.write_text("t,x\n" + "".join(f"{float(a)!r},{A * math.cos(W * a)!r}\n" for a in t))
    base = {"mps": {"dx": 0.03}, "time": {"t_end": t_end, "output_interval": 0.0}}
    runs = {}
    for name, mo in (("sine", {"phase": math.pi / 2}), ("table", {"kind": "table", "table": str(table)})):
        cfg = resolve_config("cylinder_sway_2d", [base, {"motion": mo}])
        res = run_case(cfg, tmp_path / name, progress=False)
        runs[name] = (cfg, np.loadtxt(res.run_dir / "forces.csv", delimiter=",", skiprows=1))
    (cs, a), (ct, b) = runs["sine"], runs["table"]
    assert a.shape == b.shape and a.shape[0] == round(t_end / cs.dt)
    # x_tank is x(t) itself (the crest start: x(0) = A, then A cos(omega t)), not the walls' offset
    assert np.allclose(a[:, 1], A * np.cos(W * a[:, 0]), rtol=0, atol=1e-10)  # forces.csv: 9 digits
    mt, ms = ct.tank_motion, cs.tank_motion
    assert mt.x0 == A and ms.x0 == A
    # the table's spline against the formula at the step times (h = 5 ms: ~1e-9 m, see test_motion_table)
    assert np.abs(b[:, 1] - a[:, 1]).max() < 2e-9
    # the force difference is the response to the spline's acceleration error: a rigid liquid of mass m_L
    # would feel m_L |da|; measured 0.012 N against this bound of 0.04 N (peak |Fx| 63 N)
    da = max(abs(mt.state(ti)[2] - ms.state(ti)[2]) for ti in a[:, 0])
    m_liquid = 1000.0 * 0.5 * math.pi * ct.tank.radius ** 2 * ct.tank.length
    assert 0 < da < 1e-3
    assert np.abs(b[:, 2] - a[:, 2]).max() <= m_liquid * da
    assert np.abs(a[:, 2]).max() > 30.0  # the tank did move the liquid (a real sway, not a still run)


def test_run_folder_keeps_its_motion_table(tmp_path):
    """The run folder holds a copy of the table (motion_table.csv, sha256 in provenance.json): the judge
    reads the run after the original moved, and a resume refuses a table changed since the start."""
    import hashlib
    import json

    import pytest

    from compare.runs import load_run
    from mps.run import RunError, resume_run

    table = tmp_path / "m.csv"
    t = np.linspace(0.0, 0.1, 11)
    table.write_text("t,x\n" + "".join(f"{float(a)!r},{0.01 * float(a)!r}\n" for a in t))
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "time": {"t_end": 0.03, "output_interval": 0.0},
                                               "motion": {"kind": "table", "table": str(table)}}])
    res = run_case(cfg, tmp_path / "run", progress=False)
    kept = json.loads((res.run_dir / "provenance.json").read_text())["motion_table"]
    assert (res.run_dir / "motion_table.csv").read_bytes() == table.read_bytes()
    assert kept == {"source": str(table), "copy": "motion_table.csv",
                    "sha256": hashlib.sha256(table.read_bytes()).hexdigest()}
    table.write_text("t,x\n" + "".join(f"{float(a)!r},{0.02 * float(a)!r}\n" for a in t))  # edited since
    with pytest.raises(RunError, match="changed since this run started"):
        resume_run(res.run_dir)
    table.unlink()  # the original is gone: the judge falls back on the run's copy
    run = load_run(res.run_dir)
    assert run.case.motion.kind == "table" and run.case.motion.table == str(res.run_dir / "motion_table.csv")
