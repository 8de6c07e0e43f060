"""Free-decay runs (motion.stop_time): the stopping motion, and the free-oscillation fit that reads a
natural frequency and a damping ratio off a force record."""
import math

import numpy as np
import pytest

from compare import metrics, theory as th
from mps.physics import motion


def test_stop_instant_is_the_first_crest_after_stop_time():
    f = 1.2
    assert motion.stop_instant(0.0, f, 0.0) == 0.0
    ts = motion.stop_instant(2.0, f, 0.0)
    assert ts >= 2.0 and ts - 2.0 < 0.5 / f + 1e-12
    assert math.cos(2 * math.pi * f * ts) == pytest.approx(0.0, abs=1e-12)
    assert motion.stop_instant(ts, f, 0.0) == pytest.approx(ts)  # on a crest already: stops there
    assert motion.stop_instant(0.1, f, 1.0) >= 1.0  # never inside the ramp


def test_stopped_tank_holds_its_displacement():
    A, f, stop = 0.015, 1.2, 2.0
    ts = motion.stop_instant(stop, f, 0.0)
    x_s = motion.sway_displacement(ts, A, f, 0.0)
    assert abs(x_s) == pytest.approx(A)
    for t in (ts, ts + 0.3, ts + 5.0):
        assert motion.sway_displacement(t, A, f, 0.0, stop) == x_s
        assert motion.sway_velocity(t, A, f, 0.0, stop) == 0.0
        assert motion.sway_acceleration(t, A, f, 0.0, stop) == 0.0
    e = 1e-7  # displacement and velocity are continuous through the stop
    assert motion.sway_displacement(ts - e, A, f, 0.0, stop) == pytest.approx(x_s, abs=1e-9)
    assert motion.sway_velocity(ts - e, A, f, 0.0, stop) == pytest.approx(0.0, abs=1e-6)
    # compare.theory.tank_motion (the theory's input) against the closed form written out here:
    # ramped sine before t_s, held at x(t_s) with v = a = 0 after (measured difference 0; bound a
    # few ulps of A, A w, A w^2)
    t = np.linspace(0, 4, 801)
    x, v, a = th.tank_motion(t, A, f, 0.5, stop)
    w = 2 * math.pi * f
    crests = (2 * np.arange(20) + 1) / (4 * f)            # cos(w t) = 0
    assert ts == pytest.approx(crests[crests >= stop][0], abs=1e-15)
    tt = np.minimum(t, ts)
    r = np.where(tt < 0.5, 0.5 * (1 - np.cos(math.pi * tt / 0.5)), 1.0)
    moving = t < ts
    np.testing.assert_allclose(x, A * r * np.sin(w * tt), rtol=0, atol=1.5e-17)
    assert np.all(v[~moving] == 0.0) and np.all(a[~moving] == 0.0) and np.all(x[~moving] == x_s)
    late = moving & (t > 0.5)
    np.testing.assert_allclose(v[late], A * w * np.cos(w * t[late]), rtol=0, atol=1e-16)
    np.testing.assert_allclose(a[late], -A * w * w * np.sin(w * t[late]), rtol=0, atol=1e-15)


def test_free_decay_fit_recovers_a_noisy_damped_tone():
    """30 N at 1.19 Hz, zeta = 0.02, on a 5 N offset, plus 20 N rms white noise (particle-force-like)
    and a 5 N tone at 2.3 Hz (a higher mode), sampled every 0.5 ms for 6 s."""
    rng = np.random.default_rng(3)
    t = np.arange(0, 6, 5e-4)
    fd, z = 1.19, 0.02
    wn = 2 * math.pi * fd / math.sqrt(1 - z * z)
    y = 5 + 30 * np.exp(-z * wn * t) * np.cos(2 * math.pi * fd * t + 0.7) + 5 * np.sin(2 * math.pi * 2.3 * t)
    y += rng.normal(0, 20, t.size)
    r = metrics.free_decay(t, y, 0.0, 1.2)
    assert r.frequency == pytest.approx(fd, rel=2e-3)
    assert r.damping_ratio == pytest.approx(z, abs=3e-3)
    # the 2.3 Hz tone (17 % of the decaying one) ripples the half-cycle extrema the envelope is
    # fitted to: the amplitude carries ~5 % of that ripple, frequency and damping do not
    assert r.amplitude == pytest.approx(30, rel=0.1)
    assert r.crossings == pytest.approx(fd, rel=1e-2)


def test_free_decay_of_linear_theory_gives_its_first_mode():
    """Linear theory of the paper's tank, swayed 2 s at 1.0 Hz and stopped: the fitted frequency of
    the free force is the first natural frequency f1 (higher modes carry ~2 % of the sloshing mass)."""
    theo = th.cylinder_theory(0.235, 0.5, n_modes=4)
    m = theo.modes
    f1 = math.sqrt(m.kappa[0] * m.g) / (2 * math.pi)
    t = np.arange(0, 8, 1e-3)
    fx, _ = th.force_history(m, t, 0.015, 1.0, length=0.94, ramp_time=0.5, stop_time=2.0)
    ts = motion.stop_instant(2.0, 1.0, 0.5)
    r = metrics.free_decay(t, fx, ts + 0.5, f1)
    assert f1 == pytest.approx(1.19731, rel=1e-4)
    assert r.frequency == pytest.approx(f1, rel=2e-3)
    assert abs(r.damping_ratio) < 2e-3  # no damping in the theory
    assert r.crossings == pytest.approx(f1, rel=2e-3)


def test_free_decay_command_reads_a_run_folder(tmp_path):
    """`python -m compare free-decay` on a run folder whose forces.csv is linear theory's free decay."""
    import json
    import subprocess
    import sys

    theo = th.cylinder_theory(0.235, 0.5, n_modes=4)
    t = np.arange(0, 8, 1e-3)
    fx, _ = th.force_history(theo.modes, t, 0.015, 1.0, length=0.94, ramp_time=0.5, stop_time=2.0)
    run = tmp_path / "mps_fd"
    run.mkdir()
    (run / "config.toml").write_text('case = "cylinder_sway_2d"\n[motion]\namplitude = 0.015\nfrequency = 1.0\n'
                                     'ramp_time = 0.5\nstop_time = 2.0\n[mps]\ndx = 0.01\ndim = 2\n')
    with open(run / "forces.csv", "w") as fh:
        fh.write("t,x_tank,Fx,Fy,Fz\n")
        for ti, fi in zip(t[1:], fx[1:]):
            fh.write(f"{ti:.6f},{motion.sway_displacement(ti, 0.015, 1.0, 0.5, 2.0):.9g},{fi:.9g},0,-800\n")
    p = subprocess.run([sys.executable, "-m", "compare", "free-decay", "--runs", str(run), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    (row,) = json.loads(p.stdout)
    assert row["solver"] == "MPS" and row["stop_instant_s"] == pytest.approx(2.25)
    assert row["frequency_Hz"] == pytest.approx(row["theory_f1_Hz"], rel=2e-3)
    assert abs(row["damping_ratio"]) < 2e-3
