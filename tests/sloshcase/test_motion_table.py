"""Any prescribed motion (issue 13 part 1): [motion] kind = "table" (a CSV through a cubic spline) and
the sine's phase, one definition (sloshcase.motion) for both solvers and the judge."""
import math

import numpy as np
import pytest

from sloshcase import motion as sm
from sloshcase.config import ConfigError, shared_from_dict

A, F = 0.015, 1.2
W = 2 * math.pi * F


def write_table(path, t, x, z=None, header=None):
    cols = [t, x] + ([z] if z is not None else [])
    head = header or ("t,x,z" if z is not None else "t,x")
    path.write_text("# a motion table\n" + head + "\n" +
                    "".join(",".join(repr(float(c[i])) for c in cols) + "\n" for i in range(len(t))))
    return path


def sine_table(tmp_path, h=0.005, t_end=2.0, name="sine.csv"):
    t = np.round(np.arange(0.0, t_end + 0.5 * h, h), 12)
    return write_table(tmp_path / name, list(t), list(A * np.sin(W * t)))


def shared(tmp_path, table, t_end=2.0, **motion):
    return shared_from_dict({"motion": {"kind": "table", "table": str(table), **motion}, "time": {"t_end": t_end}})


@pytest.mark.parametrize("h", [0.005, 0.02])
def test_table_of_the_sine_is_the_sine(tmp_path, h):
    """Spline of A sin(omega t) sampled every h against the formula, at 4001 instants.  Tolerances are
    the cubic-spline error bounds of Hall & Meyer 1976 (J. Approx. Theory 16: 105-122) with
    |x''''| = A omega^4: 5/384 h^4, h^3/24, 3/8 h^2 times A omega^4 for x, v, a.  They hold away
    from the ends (measured 0.19-0.22 of them); the first and last 4 intervals carry the not-a-knot
    end conditions, measured up to 3.0x the bounds (v at h = 20 ms): checked there against 4x."""
    s = shared(tmp_path, sine_table(tmp_path, h))
    mo, ref = sm.from_config(s.motion), sm.SineMotion(A, F)
    assert isinstance(mo, sm.TableMotion)
    tt = np.linspace(0.0, 2.0, 4001)
    err = np.abs(np.array([np.subtract(mo.state(t), ref.state(t)) for t in tt]))
    bound = A * W ** 4 * np.array([5 / 384 * h ** 4, h ** 3 / 24, 3 / 8 * h ** 2])
    inner = (tt > 4 * h) & (tt < 2.0 - 4 * h)
    assert np.all(err[inner].max(axis=0) <= bound), (err[inner].max(axis=0) / bound)
    assert np.all(err.max(axis=0) <= 4 * bound), (err.max(axis=0) / bound)
    assert mo.x0 == pytest.approx(0.0, abs=1e-15) and not mo.has_heave


def test_spline_matches_scipy_not_a_knot():
    """An independent implementation of the same spline (scipy's CubicSpline, not-a-knot)."""
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(3)
    for n in (4, 5, 9):
        t = np.cumsum(rng.uniform(0.05, 0.3, n)) - 0.05
        x = rng.normal(size=n)
        mo, cs = sm.TableMotion(list(t), list(x)), CubicSpline(t, x)
        for ti in np.linspace(t[0], t[-1], 301):
            ref = np.array([cs(ti), cs(ti, 1), cs(ti, 2)], dtype=float)
            # same arithmetic up to rounding: 1e-10 of the largest derivative met on the table
            assert np.allclose(mo.state(ti), ref, rtol=0, atol=1e-10 * max(1.0, np.abs(cs(t, 2)).max()))


def test_phase_half_pi_starts_at_rest_at_a_crest():
    s = shared_from_dict({"motion": {"phase": math.pi / 2, "amplitude": A, "frequency": F}})
    mo = sm.from_config(s.motion)
    x, v, a = mo.state(0.0)
    assert x == pytest.approx(A, rel=1e-15) and v == pytest.approx(0.0, abs=1e-15)
    assert a == pytest.approx(-A * W * W, rel=1e-14)
    assert mo.offset(0.0) == 0.0 and mo.offset(0.5 / F) == pytest.approx(-2 * A, rel=1e-12)
    # the former (phase-free) expressions: x(t) = A sin(omega t + pi/2) = A cos(omega t)
    for t in (0.1, 0.33, 1.7):
        assert mo.state(t)[0] == pytest.approx(A * math.cos(W * t), abs=1e-17)


def test_phase_zero_is_bit_identical_to_the_former_formula():
    mo = sm.from_config(shared_from_dict({"motion": {"ramp_time": 0.5, "stop_time": 2.0}, "time": {"t_end": 3}}).motion)
    for t in np.linspace(0.0, 3.0, 97):
        w = 2 * math.pi * F
        r = 0.5 * (1 - math.cos(math.pi * t / 0.5)) if t < 0.5 else 1.0
        if t < sm.stop_instant(2.0, F, 0.5):
            assert mo.state(t)[0] == 0.015 * r * math.sin(w * t)  # exact, not approximate


def test_stop_instant_with_phase_is_a_crest():
    for ph in (0.0, 0.7, math.pi / 2, -1.0, 3.0):
        ts = sm.stop_instant(2.0, F, 0.0, ph)
        assert ts >= 2.0 and ts - 2.0 < 0.5 / F + 1e-12
        assert math.cos(W * ts + ph) == pytest.approx(0.0, abs=1e-12)


def bad(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, words", [
    ("t,x\n0,0\n0.5,0.01\n0.4,0.0\n1.0,0\n2.0,0\n", ["motion.table", "not strictly increasing", "data row 3"]),
    ("t,x\n0,0\n0.5,nan\n1,0\n1.5,0\n2,0\n", ["motion.table", "NaN", "column x"]),
    ("t,x\n0,0\n1,0.01\n2,0\n", ["motion.table", "3 rows", "at least 4"]),
    ("t,x\n0,0\n0.5,0.01\n1.0,0\n1.5,0.01\n", ["motion.table", "ends at t = 1.5 s", "time.t_end = 2"]),
    ("t,z\n0,0\n1,0\n1.5,0\n2,0\n", ["motion.table", "missing column 'x'"]),
    ("x\n0\n1\n1.5\n2\n", ["motion.table", "missing column 't'"]),
    ("t,x,y\n0,0,0\n1,0,0\n1.5,0,0\n2,0,0\n", ["motion.table", "unknown column 'y'", "t, x, z"]),
    ("t,x,roll\n0,0,0\n1,0,0\n1.5,0,0\n2,0,0\n", ["motion.table", "roll", "only pitch"]),
    ("t,x\n0,0\n1,abc\n1.5,0\n2,0\n", ["motion.table", "'abc' is not a number"]),
    ("t,x\n0,0\n1,0\n1.5\n2,0\n", ["motion.table", "data row 3 has 1 values"]),
    ("t,x\n0.1,0\n1,0\n1.5,0\n2,0\n", ["motion.table", "starts at t = 0.1 s"]),
    ("t,x\n0,0\n1,0.3\n1.5,0\n2,0\n", ["motion.table", "moves", "< tank.radius = 0.235 m"]),
    ("", ["motion.table", "empty table"]),
])
def test_bad_tables_get_one_line_errors(tmp_path, text, words):
    p = bad(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        shared(tmp_path, p)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_table_key_errors(tmp_path):
    with pytest.raises(ConfigError, match="motion.table = ''.*CSV file path"):
        shared_from_dict({"motion": {"kind": "table"}})
    with pytest.raises(ConfigError, match="motion.table.*cannot read the file"):
        shared_from_dict({"motion": {"kind": "table", "table": str(tmp_path / "none.csv")}})
    p = sine_table(tmp_path)
    with pytest.raises(ConfigError, match="motion.ramp_time = 0.5.*0 with motion.kind = 'table'"):
        shared(tmp_path, p, ramp_time=0.5)
    with pytest.raises(ConfigError, match="motion.table.*unless motion.kind = 'table'"):
        shared_from_dict({"motion": {"table": str(p)}})
    with pytest.raises(ConfigError, match="motion.kind = 'spline'; allowed: sine, table"):
        shared_from_dict({"motion": {"kind": "spline"}})
    with pytest.raises(ConfigError, match="motion.phase"):
        shared_from_dict({"motion": {"phase": 7.0}})


def test_relative_table_path_is_relative_to_the_case_file(tmp_path, monkeypatch):
    from foam_cases import config as fconfig
    from mps.run import resolve_config

    d = tmp_path / "case"
    d.mkdir()
    sine_table(d, name="m.csv")
    toml = d / "c.toml"
    toml.write_text('case = "cylinder_sway_2d"\n[motion]\nkind = "table"\ntable = "m.csv"\n[time]\nt_end = 1.0\n'
                    '[mps]\ndx = 0.03\n')
    monkeypatch.chdir(tmp_path)  # not the file's directory
    for cfg in (resolve_config(str(toml)), fconfig.load(toml)):
        assert cfg.motion.table == str((d / "m.csv").resolve())


def test_heave_and_pitch_columns_reach_both_solvers(tmp_path):
    """A z column (heave) and a pitch column (degrees) are read into the motion object; the MPS solver
    takes both (mps.physics.motion.RigidState, tests/mps/test_rigid_motion.py); a pitch that does not
    start at 0 or reaches the sanity bound is refused by name."""
    from mps.run import resolve_config

    t = list(np.linspace(0.0, 1.0, 11))
    p = write_table(tmp_path / "xz.csv", t, [0.0] * 11, [0.01 * ti for ti in t])
    mo = sm.from_config(shared(tmp_path, p, t_end=1.0).motion)
    assert mo.has_heave and mo.heave(0.5) == pytest.approx((0.005, 0.01, 0.0), abs=1e-12)
    cfg = resolve_config("cylinder_sway_2d", [{"mps": {"dx": 0.03}, "time": {"t_end": 1.0},
                                               "motion": {"kind": "table", "table": str(p)}}])
    assert cfg.tank_motion.has_heave and not cfg.tank_motion.has_pitch
    q = tmp_path / "pitch.csv"
    q.write_text("t,x,pitch\n" + "".join(f"{float(ti)!r},0,{2.0 * float(ti)!r}\n" for ti in t))
    mo = sm.from_config(shared(tmp_path, q, t_end=1.0).motion)
    assert mo.has_pitch and mo.pitch(0.5) == pytest.approx((math.radians(1.0), math.radians(2.0), 0.0), abs=1e-12)
    for rows, words in (("t,x,pitch\n0,0,1\n1,0,1\n2,0,1\n3,0,1\n", "must be 0"),
                        ("t,x,pitch\n0,0,0\n1,0,40\n2,0,40\n3,0,40\n", "allowed: < 30")):
        r = tmp_path / "bad_pitch.csv"
        r.write_text(rows)
        with pytest.raises(ConfigError, match=words):
            shared(tmp_path, r, t_end=1.0)
    with pytest.raises(ConfigError, match="motion.pivot"):
        resolve_config("cylinder_sway_2d", [{"motion": {"pivot": [0.0]}}])