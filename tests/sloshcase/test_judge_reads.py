"""The judge reads a run folder through sloshcase: typed shared sections (one set of defaults, no
literal fallbacks in compare) and the resolution the run's summary.json states."""
import json

import pytest

from compare import score
from compare.runs import load_run
from sloshcase.config import Tank
from tests.compare import fixtures


def test_missing_tank_length_is_the_shared_default_not_a_literal(tmp_path):
    full = load_run(fixtures.make_run(tmp_path / "a", "mps", 1.0, snapshots=False))
    d = fixtures.make_run(tmp_path / "b", "mps", 1.0, snapshots=False)
    text = (d / "config.toml").read_text()
    assert f"length = {fixtures.L}\n" in text
    (d / "config.toml").write_text(text.replace(f"length = {fixtures.L}\n", ""))
    bare = load_run(d)
    assert bare.case.tank.length == Tank().length == fixtures.L == 0.94  # compare used to fall back to 1.0
    assert score.theory_point(bare.config, 1.0) == score.theory_point(full.config, 1.0)
    assert score.config_differences(bare.config, full.config) == []


def test_resolution_is_what_the_summary_states(tmp_path):
    d = fixtures.make_run(tmp_path, "openfoam", 1.2, dx=0.01, snapshots=False)
    text = (d / "config.toml").read_text().replace("cell_size = 0.01\n", "")  # only foam.res = "coarse"
    (d / "config.toml").write_text(text)
    assert load_run(d).resolution is None  # no preset table in the judge: the run folder must say
    s = json.loads((d / "summary.json").read_text())
    s["cell_size_m"] = 0.0075
    (d / "summary.json").write_text(json.dumps(s))
    assert load_run(d).resolution == 0.0075


def test_bad_shared_value_in_a_run_folder_is_named(tmp_path):
    d = fixtures.make_run(tmp_path, "mps", 1.0, snapshots=False)
    (d / "config.toml").write_text((d / "config.toml").read_text().replace("fill = 0.5", "fill = 1.5"))
    with pytest.raises(ValueError, match=r"config.toml: tank.fill = 1.5 is out of range"):
        load_run(d).case
