"""One test per class of bad input (issue 2, item 7): a one-line error naming the key or value
and the allowed range, exit code 2, and nothing written."""
import os
import subprocess
import sys

import pytest

from mps.config import ConfigError, from_dict, parse_override
from mps.run import resolve_config


def _cli(*args, tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "mps", "run", *args, "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    return p, out


@pytest.mark.parametrize("args, words", [
    (["cylinder_sway_2d", "--set", "mps.foo=1"], ["mps.foo", "valid keys", "dx"]),
    (["cylinder_sway_2d", "--set", "bogus.x=1"], ["bogus", "valid"]),
    (["cylinder_sway_2d", "--dx", "0"], ["mps.dx", "> 0"]),
    (["cylinder_sway_2d", "--dx", "-0.01"], ["mps.dx", "> 0"]),
    (["cylinder_sway_2d", "--fill", "1.0"], ["tank.fill", "0 < fill < 1"]),
    (["cylinder_sway_2d", "--fill", "0"], ["tank.fill"]),
    (["cylinder_sway_2d", "--amplitude", "-0.01"], ["motion.amplitude", ">= 0"]),
    (["cylinder_sway_2d", "--freq", "0"], ["motion.frequency", "> 0"]),
    (["cylinder_sway_2d", "--dt", "0.01"], ["mps.dt", "courant_max"]),
    (["cylinder_sway_2d", "--set", "output.probes=[[0.5, 0.0, 0.0]]"], ["output.probes", "outside"]),
    (["cylinder_sway_2d", "--set", "mps.dtype=\"float16\""], ["mps.dtype", "float64"]),
    (["no_such_case"], ["unknown case", "cylinder_sway"]),
    (["/nonexistent/case.toml"], ["cannot read"]),
    (["cylinder_sway_2d", "--backend", "opencl"], ["unknown backend", "cpu"]),
])
def test_cli_rejects_bad_input(args, words, tmp_path):
    p, out = _cli(*args, tmp_path=tmp_path)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()


def test_existing_run_folder_is_not_overwritten(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "forces.csv").write_text("precious\n")
    p = subprocess.run([sys.executable, "-m", "mps", "run", "hydrostatic_cylinder", "--dx", "0.047", "--t-end", "0.01",
                        "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=120)
    # exit 2: an existing folder is an input mistake (issue 14 item 8; it was 1 before the run-folder lock)
    assert p.returncode == 2 and "--force" in p.stderr
    assert (out / "forces.csv").read_text() == "precious\n"


def test_toml_file_errors(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('case = "cylinder_sway_2d"\n[tank]\nradius = "big"\n')
    with pytest.raises(ConfigError, match="tank.radius"):
        resolve_config(str(f))
    f.write_text('case = "cylinder_sway_2d"\n[tank\n')
    with pytest.raises(ConfigError, match="not valid TOML"):
        resolve_config(str(f))
    f.write_text('[tank]\nradius = 0.2\n')
    with pytest.raises(ConfigError, match="case"):
        resolve_config(str(f))


def test_overrides_parse_as_data():
    assert parse_override("mps.dx=0.005") == {"mps": {"dx": 0.005}}
    assert parse_override("mps.collision=false") == {"mps": {"collision": False}}
    # a bare word stays a string: nothing is evaluated
    assert parse_override("mps.dtype=__import__('os')") == {"mps": {"dtype": "__import__('os')"}}
    with pytest.raises(ConfigError):
        parse_override("nokey")
    with pytest.raises(ConfigError):
        from_dict({"case": "x", "mps": {"dtype": "__import__('os')"}})


def test_shared_case_file_with_foam_section_is_accepted(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('case = "cylinder_sway_2d"\n[motion]\nfrequency = 1.1\n[foam]\nres = "coarse"\n')
    assert resolve_config(str(f)).motion.frequency == 1.1
