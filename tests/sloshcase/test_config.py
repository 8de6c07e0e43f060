"""The shared sections: one set of ranges, the same one-line error from both solvers' loaders;
--set parsing; the TOML writer round-trips."""
import pytest

import foam_cases.config as F
import mps.config as M
from mps.run import resolve_config
from sloshcase import config as S


@pytest.mark.parametrize("sec, key, value, words", [
    # the three ranges that used to differ between the two sides (sloshcase/config.py docstring)
    ("fluid", "nu", -1e-6, ["fluid.nu", "0 <= nu <= 1"]),
    ("fluid", "nu", 2.0, ["fluid.nu", "0 <= nu <= 1"]),
    ("motion", "amplitude", 0.3, ["motion.amplitude", "< tank.radius = 0.235"]),
    ("motion", "amplitude", -0.01, ["motion.amplitude", ">= 0"]),
    ("motion", "ramp_time", 20.0, ["motion.ramp_time", "<= time.t_end = 10"]),
    ("tank", "fill", 1.0, ["tank.fill", "0 < fill < 1"]),
    ("tank", "length", float("nan"), ["tank.length", "finite"]),
    ("time", "t_end", 0.0, ["time.t_end", "0 < t_end"]),
])
def test_both_solvers_refuse_the_same_shared_value_with_the_same_line(sec, key, value, words):
    msgs = []
    for load in (lambda d: M.from_dict({"case": "cylinder_sway_2d", "mps": {"dx": 0.01}, **d}),
                 lambda d: F.from_dict({"case": "cylinder_sway_2d", **d}),
                 S.shared_from_dict):
        with pytest.raises(S.ConfigError) as e:
            load({sec: {key: value}})
        msgs.append(str(e.value))
    assert msgs[0] == msgs[1] == msgs[2], msgs
    assert "\n" not in msgs[0] and all(w in msgs[0] for w in words), msgs[0]


def test_reconciled_ranges_accept_what_both_sides_now_share():
    # nu = 0 (inviscid) was refused by the OpenFOAM side only; both accept it now
    assert F.from_dict({"case": "cylinder_sway_2d", "fluid": {"nu": 0.0}}).fluid.nu == 0.0
    assert M.from_dict({"case": "hydrostatic_cylinder", "fluid": {"nu": 0.0}}).fluid.nu == 0.0
    # a box tank: the amplitude bound is half its width
    with pytest.raises(S.ConfigError, match=r"tank.width / 2 = 0.5"):
        M.from_dict({"case": "box_sway", "tank": {"shape": "box"}, "motion": {"amplitude": 0.6}})
    # a run shorter than its snapshot interval is a smoke run for both (OpenFOAM writes the end time)
    fc = F.from_dict({"case": "cylinder_sway_2d", "time": {"t_end": 0.02}})
    assert fc.write_interval == 0.02


def test_one_error_class_and_shared_dataclasses():
    assert M.ConfigError is F.ConfigError is S.ConfigError
    assert M.Tank is F.Tank is S.Tank and M.Motion is F.Motion is S.Motion
    assert M.Fluid is F.Fluid is S.Fluid and M.Time is F.Time is S.Time


def test_unknown_shared_key_is_named():
    with pytest.raises(S.ConfigError, match=r"unknown key 'tank.radiuss'; valid keys of \[tank\]: shape"):
        S.shared_from_dict({"tank": {"radiuss": 0.2}})


def test_set_parsing():
    assert S.parse_override("motion.frequency=1.2") == {"motion": {"frequency": 1.2}}
    assert S.parse_override("output.probes=[[0.2, 0.0, -0.1]]") == {"output": {"probes": [[0.2, 0.0, -0.1]]}}
    assert S.parse_override('mps.dtype="float32"') == {"mps": {"dtype": "float32"}}
    assert S.parse_override("foam.mesh=ogrid") == {"foam": {"mesh": "ogrid"}}  # a bare word
    assert S.parse_override("case=box_sway") == {"case": "box_sway"}
    for bad in ("motion.frequency", "frequency=1", "a.b.c=1"):
        with pytest.raises(S.ConfigError, match="section.key=value"):
            S.parse_override(bad)


def test_toml_round_trip_of_both_solvers_configs(tmp_path):
    cfg = resolve_config("cylinder_sway_2d", [{"output": {"probes": [[0.235, 0.0, 0.0]]}}, {"mps": {"dx": 0.01}}])
    text = S.to_toml(cfg.to_dict())
    f = tmp_path / "m.toml"
    f.write_text(text)
    assert resolve_config(str(f)) == cfg
    fc = F.load(None, {"case": "cylinder_sway_2d", "output": {"probes": [[0.2, 0.0, -0.1]]}, "foam": {"np": 2}})
    f2 = tmp_path / "f.toml"
    f2.write_text(S.to_toml(fc.to_dict()))
    assert F.load(f2) == fc
    # the shared sections of either file read back typed, the same on both sides
    assert S.load_shared(f) == S.Shared(cfg.tank, cfg.motion, cfg.fluid, cfg.time)
    assert S.load_shared(f2) == S.Shared(fc.tank, fc.motion, fc.fluid, fc.time)
