"""Reading run folders, scoring and reports, on small synthetic fixture runs."""
import json
import math

import numpy as np
import pytest

from compare import convergence as C
from compare import report, score
from compare.cli import main as cli_main
from compare.config import ConfigError
from compare.reference import paper_peak, thresholds
from compare.runs import load_run, read_forces

from .fixtures import make_run


@pytest.fixture(scope="module")
def runs_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    for f in (1.0, 1.2):   # snapshots at 1.0 Hz only (rendering is the slow part)
        make_run(root, "mps", f, seed=1, snapshots=f == 1.0)
        make_run(root, "openfoam", f, gain=1.05, noise=0.5, seed=2, snapshots=f == 1.0)
    return root


def test_run_folder_reading_and_errors(runs_dir, tmp_path):
    r = load_run(runs_dir / "mps_f1_dx10")
    assert r.solver == "mps" and r.frequency == 1.0 and r.resolution == 0.01 and r.dim == 2
    assert r.t[0] == 0.0 and len(r.t) == len(r.fx)
    foam = load_run(runs_dir / "openfoam_f1_dx10")
    assert foam.solver == "openfoam" and foam.label == "OpenFOAM"
    bad = tmp_path / "forces.csv"
    bad.write_text("t,x,Fx,Fy,Fz\n0,0,0,0,0\n1,0,0,0,0\n")
    with pytest.raises(ConfigError, match="header"):
        read_forces(bad)
    bad.write_text("t,x_tank,Fx,Fy,Fz\n0,0,0,0,0\n0,0,0,0,0\n")
    with pytest.raises(ConfigError, match="increasing"):
        read_forces(bad)


def test_reference_data_files():
    thr = thresholds()
    assert thr["window"]["last_cycles"] >= 3
    for f, peak in ((1.0, 100.0), (1.1, 220.0), (1.2, 220.0), (1.3, 120.0), (1.4, 90.0)):
        assert paper_peak(f)["peak_force_n"] == peak
    assert paper_peak(1.25) is None


def test_scores_have_every_pair_and_numbers(runs_dir):
    thr = thresholds()
    runs = {"mps": load_run(runs_dir / "mps_f1_dx10"), "openfoam": load_run(runs_dir / "openfoam_f1_dx10")}
    fs = score.score_frequency(1.0, runs, thr)
    pairs = {v.pair for v in fs.verdicts}
    assert pairs == {"MPS vs OpenFOAM", "MPS vs paper", "OpenFOAM vs paper", "MPS vs theory",
                     "OpenFOAM vs theory", "paper vs theory"}
    by = {(v.pair, v.metric): v for v in fs.verdicts}
    # The two fixtures differ by a 5 % gain: peak and harmonic differences near 5 %, PASS.
    v = by[("MPS vs OpenFOAM", "peak_rel")]
    # |a - b| / |b| with b = 1.05 a: 0.05 / 1.05 = 0.0476; measured 0.0463 (the fixtures' noise)
    assert v.value == pytest.approx(0.05 / 1.05, abs=0.004)
    assert v.verdict == "PASS"
    assert by[("MPS vs OpenFOAM", "xcorr")].value > 0.98
    # The fixture's force is single-peaked (8 % third harmonic), like the paper's at 1.0 Hz.
    assert by[("MPS vs paper", "double_share")].verdict == "PASS"
    assert by[("MPS vs paper", "double_share")].value <= 0.2
    # The start spike is excluded from the peak statistics.
    m = fs.metrics["mps"]
    assert m.spike[0] > 3 * m.peak.max
    # The start impulse matches the theory's frozen-surface impulse (the fixture puts it in one
    # step); the fixture's added third harmonic contributes ~ +0.3 N s over the 0.05 s span (~9 %).
    vi = by[("MPS vs theory", "impulse_rel")]
    assert vi.verdict == "PASS" and 0.03 < vi.value < 0.12
    # At 1.0 Hz the theory applies (detuning 0.16) and the fixture follows it (3 % damping, 8 % 3rd).
    # (measured 0.058 against the 0.25 threshold: PASS)
    vt = by[("MPS vs theory", "harmonic_rel")]
    assert vt.verdict == "PASS" and vt.value < 0.12
    # Near resonance, theory comparisons are N/A with the reason.
    fs12 = score.score_frequency(1.2, {"mps": load_run(runs_dir / "mps_f1.2_dx10")}, thr)
    # (the start impulse and the weight hold at every frequency, and are scored there too; the
    # fixture's third harmonic spoils its impulse at 1.2 Hz, not its weight)
    assert [v.verdict for v in fs12.verdicts if v.metric == "weight_rel"] == ["PASS"]
    # (the third harmonic alone adds 0.08 max|Fx| (1 - cos 0.3 pi) / (3 w) = 19 % of the theory's
    # impulse at 1.2 Hz; measured impulse_rel 0.157 against the 0.15 threshold: FAIL)
    (vi12,) = [v for v in fs12.verdicts if v.metric == "impulse_rel"]
    assert vi12.verdict == "FAIL" and 0.15 < vi12.value < 0.25, vi12
    na = [v for v in fs12.verdicts if "theory" in v.pair and v.metric not in ("impulse_rel", "weight_rel")]
    assert na and all(v.verdict == "N/A" for v in na)
    assert any("near resonance" in v.detail for v in na)
    assert "OpenFOAM" in fs12.missing


def test_report_pages_figures_and_tables(runs_dir, tmp_path):
    out = tmp_path / "rep"
    res = report.build([runs_dir], out)
    assert res["counts"]["PASS"] > 0
    for fd in ("f1.0", "f1.2"):
        md = (out / fd / "report.md").read_text()
        html = (out / fd / "report.html").read_text()
        for png in ("history.png", "spectrum.png"):
            _assert_not_blank(out / fd / png)
            assert f"]({png})" in md
        snaps = sorted((out / fd).glob("snap_*.png"))
        assert len(snaps) == (8 if fd == "f1.0" else 0)   # 4 phases x 2 solvers
        for s in snaps:
            _assert_not_blank(s)
        assert html.count("data:image/png;base64,") == 2 + len(snaps)
        assert "src='snap" not in html                  # self-contained
        # Every table row has its numbers: no empty metric cell in the solver rows.
        for line in md.splitlines():
            if line.startswith("| MPS |") or line.startswith("| OpenFOAM |"):
                cells = [c.strip() for c in line.strip("|").split("|")]
                assert all(cells[:5]) and "nan" not in line, line
        assert "0123456789" in md                       # provenance shown
    idx = (out / "index.md").read_text()
    _assert_not_blank(out / "sweep.png")
    assert "f1.0/report.html" in idx and "~100" in idx and "~220" in idx
    data = json.loads((out / "scores.json").read_text())
    assert {f["frequency_hz"] for f in data["frequencies"]} == {1.0, 1.2}


def _assert_not_blank(png):
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    flat = img[..., :3].reshape(-1, 3)
    # Not one colour: a real plot has many distinct colours and no single colour covers > 97 %.
    values, counts = np.unique((flat * 255).astype(np.uint8), axis=0, return_counts=True)
    assert len(values) > 20 and counts.max() / counts.sum() < 0.97, png


def test_resolution_study_and_gci(tmp_path):
    # Known answer: phi = 100 + 40 h^2 (h in units of 10 mm) -> order 2, extrapolated 100.
    gs = C.grid_study([0.005, 0.01, 0.02], [100 + 40 * 0.25, 100 + 40 * 1, 100 + 40 * 4])
    assert gs.order == pytest.approx(2.0, rel=1e-9)
    assert gs.extrapolated == pytest.approx(100.0, rel=1e-12)
    assert gs.gci_fine == pytest.approx(1.25 * abs(110 - 140) / 110 / 3, rel=1e-9)
    # Non-constant ratio (1.5, 2): Celik's iteration recovers p = 2.
    hs = [0.01, 0.015, 0.03]
    gs2 = C.grid_study(hs, [100 + 40 * (h / 0.01) ** 2 for h in hs])
    assert gs2.order == pytest.approx(2.0, rel=1e-6) and gs2.extrapolated == pytest.approx(100.0, rel=1e-6)
    # Oscillatory convergence is flagged.
    assert C.grid_study([1, 2, 4], [10.0, 11.0, 10.5]).oscillatory
    # Three fixture runs whose amplitude depends on resolution as 1 + 0.2 (dx/0.02)^2.
    runs = [load_run(make_run(tmp_path, "mps", 1.0, dx=dx, gain=1 + 0.2 * (dx / 0.02) ** 2, noise=0.0,
                              snapshots=False)) for dx in (0.02, 0.01, 0.005)]
    st = score.resolution_study(runs, thresholds())
    assert st["order"] == pytest.approx(2.0, abs=0.3)
    # GCI of the finest pair, r = 2, p = 2: 1.25 |phi_2 - phi_1| / phi_1 / (2^2 - 1) with the peak's
    # gain 1 + 0.2 (dx / 0.02)^2: 1.25 (0.05 - 0.0125) / 1.0125 / 3 = 0.0154; measured 0.0150
    assert st["gci_fine"] == pytest.approx(1.25 * (0.05 - 0.0125) / 1.0125 / 3, rel=0.06)
    assert st["verdict"] == "PASS" and st["gci_fine"] < thresholds()["convergence"]["gci_fine_max"]
    # The report shows it.
    res = report.build([tmp_path], tmp_path / "rep")
    md = (tmp_path / "rep" / "f1.0" / "report.md").read_text()
    assert "## Resolution study" in md and "20, 10, 5" not in md and "5, 10, 20" in md
    _assert_not_blank(tmp_path / "rep" / "f1.0" / "convergence.png")
    assert res["resolution_studies"][0]["solver"] == "MPS"


def test_score_cli_and_run_dry_run(runs_dir, capsys, tmp_path):
    assert cli_main(["score", "--runs", str(runs_dir), "--freq", "1.0"]) == 0
    out = capsys.readouterr().out
    assert "MPS vs OpenFOAM" in out and "PASS" in out
    assert cli_main(["run", "--freq", "1.2", "--res", "coarse", "--root", str(tmp_path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "--dx 0.01" in out and "--res coarse" in out and "cylinder_sway_2d" in out
    assert cli_main(["run", "--res", "nonsense", "--dry-run"]) == 2
    assert "nonsense" in capsys.readouterr().err


def test_run_reuse(tmp_path, monkeypatch):
    from compare import orchestrate as O

    req = {"solver": "mps", "label": "x", "args": ["run", "cylinder_sway_2d", "--freq", "1"]}
    d = O.folder(tmp_path, "coarse", req)
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({"status": "completed"}))
    (d / "forces.csv").write_text("t,x_tank,Fx,Fy,Fz\n")
    (d / "request.json").write_text(json.dumps(req))
    assert O.ensure(req, d) == (d, "reused")
    # An unfinished run is kept aside, never overwritten.
    (d / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    calls = []

    def fake_solver(cmd):
        calls.append(cmd)
        d.mkdir()
        (d / "forces.csv").write_text("t,x_tank,Fx,Fy,Fz\n")
        return 0

    monkeypatch.setattr(O.subprocess, "call", fake_solver)
    monkeypatch.setattr(O, "_mps_available", lambda: True)
    _, status = O.ensure(req, d)
    assert status == "completed" and calls and (tmp_path / "coarse" / f"{d.name}.interrupted-1").is_dir()
    # Different requests go to different folders.
    req2 = {**req, "args": req["args"] + ["--dx", "0.005"]}
    assert O.folder(tmp_path, "coarse", req2) != d


def test_runs_of_different_cases_are_not_compared(tmp_path):
    a = load_run(make_run(tmp_path / "a", "mps", 1.0, snapshots=False))
    b_dir = make_run(tmp_path / "b", "openfoam", 1.0, snapshots=False)
    cfg = (b_dir / "config.toml").read_text().replace("fill = 0.5", "fill = 0.6")
    (b_dir / "config.toml").write_text(cfg)
    fs = score.score_frequency(1.0, {"mps": a, "openfoam": load_run(b_dir)}, thresholds())
    (v,) = [v for v in fs.verdicts if v.pair == "MPS vs OpenFOAM"]
    assert v.verdict == "N/A" and "tank.fill 0.5 vs 0.6" in v.detail


def test_snapshot_fallback_renderer(runs_dir, tmp_path):
    from compare import snapshots

    for solver in ("mps", "openfoam"):
        entries = snapshots.read_pvd(runs_dir / f"{solver}_f1_dx10" / "snapshots.pvd")
        assert entries and all(p.is_file() for _, p in entries)
        out = snapshots.render(entries[-1][1], tmp_path / f"{solver}.png", solver, solver, 0.235,
                               x_shift=0.01, use_pyvista=False)
        _assert_not_blank(out)


def test_pyvista_snapshot_on_a_headless_machine_prints_no_x_warning(runs_dir, tmp_path):
    """Issue 13: `make` printed `vtkXOpenGLRenderWindow ... bad X server connection` for every
    pyvista snapshot on a machine without a display.  Rendered in a fresh interpreter without
    DISPLAY, the snapshot must be written and stderr must not mention X."""
    import os
    import subprocess
    import sys

    pytest.importorskip("pyvista")
    from compare import snapshots

    entries = snapshots.read_pvd(runs_dir / "mps_f1_dx10" / "snapshots.pvd")
    out = tmp_path / "mps.png"
    code = ("from pathlib import Path; from compare import snapshots; "
            f"snapshots.render(Path({str(entries[-1][1])!r}), Path({str(out)!r}), 'mps', 'mps', 0.235, use_pyvista=True)")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW")}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    assert "X server" not in r.stderr and "XOpenGL" not in r.stderr, r.stderr
    _assert_not_blank(out)


def test_sweep_page_links_the_validation_and_damping_pages(runs_dir, tmp_path):
    """Issue 13: the gallery pages (`make validate`) and the free-decay table (`make damping`),
    written beside the sweep's folder, are linked from its index; none are listed when absent."""
    out = tmp_path / "reports" / "coarse"
    report.build([runs_dir], out)
    assert "Other reports" not in (out / "index.md").read_text()
    (tmp_path / "reports" / "validate").mkdir()
    (tmp_path / "reports" / "validate" / "faltinsen_2000.md").write_text("# F\n")
    (tmp_path / "reports" / "damping").mkdir()
    (tmp_path / "reports" / "damping" / "index.md").write_text("# D\n")
    report.build([runs_dir], out)
    md = (out / "index.md").read_text()
    assert "(../validate/faltinsen_2000.md)" in md and "(../damping/index.md)" in md
