"""Table-driven bad input for both command lines (issue 6, items 6 and 7): injection attempts into
the OpenFOAM parameters, path traversal in names, missing files, bad resume targets.  Each gets one
line on stderr naming the value, a non-zero exit, and nothing written.  No OpenFOAM is needed: the
input is checked before OpenFOAM is looked for."""
import os
import subprocess
import sys

import pytest

from foam_cases.dictionary import DictionaryValueError, format_value

ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def run(mod, *args):
    return subprocess.run([sys.executable, "-m", mod, *args], capture_output=True, text=True, env=ENV, timeout=120)


FOAM_ARGS = [
    (["--case", "../x"], "case = '../x'"),
    (["--case", "../../etc/passwd"], "case = '../../etc/passwd'"),
    (["--case", "/tmp/x"], "case = '/tmp/x'"),
    (["--case", "cylinder_sway;rm -rf ~"], "case = 'cylinder_sway;rm -rf ~'"),
    (["--case", "$HOME"], "case = '$HOME'"),
    (["--res", "coarse;"], "foam.res = 'coarse;'"),
    (["--res", "#include \"/etc/passwd\""], "foam.res"),
    (["--mesh", "#codeStream"], "foam.mesh = '#codeStream'"),
    (["--mesh", "$mesh"], "foam.mesh = '$mesh'"),
    (["--freq", "nan"], "motion.frequency"),
    (["--freq", "inf"], "motion.frequency"),
    (["--freq", "1;"], "invalid float value"),
    (["--np", "0"], "foam.np"),
    (["--t-end", "-1"], "time.t_end"),
    (["--config", "/nonexistent/c.toml"], "cannot read"),
    (["--bogus"], "unrecognized arguments"),
]

FOAM_TOML = [
    ('[foam]\nres = "coarse; #codeStream { code #{ system(\\"id\\"); #}; }"\n', "foam.res"),
    ('[foam]\nmesh = "$FOAM_CASE/../x"\n', "foam.mesh"),
    ('[fluid]\nrho = "1000; #include \\"/etc/passwd\\""\n', "fluid.rho"),
    ('[motion]\nfrequency = "1.0 $x"\n', "motion.frequency"),
    ('[tank]\nshape = "cylinder;"\n', "tank.shape"),
    ('[foam]\nbogus = 1\n', "foam.bogus"),
    ('[output]\nprobes = [[0.0, 0.0, "0; #include"]]\n', "output.probes"),
    ('case = "../x"\n', "case = '../x'"),
    ('[tank\nradius = 1\n', "not valid TOML"),
]


@pytest.mark.parametrize("args, words", FOAM_ARGS, ids=[" ".join(a) for a, _ in FOAM_ARGS])
def test_foam_cli_rejects(args, words, tmp_path):
    out = tmp_path / "run"
    base = [] if any(a in args for a in ("--case", "--config")) else ["--case", "cylinder_sway_2d"]
    p = run("foam_cases", "run", *base, *args, "--out", str(out))
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("foam_cases: error:") and words in lines[0], p.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text, words", FOAM_TOML, ids=[w for _, w in FOAM_TOML])
def test_foam_toml_rejects(text, words, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(text if text.startswith("case") or text.startswith("[tank\n") else 'case = "cylinder_sway_2d"\n' + text)
    out = tmp_path / "run"
    p = run("foam_cases", "run", "--config", str(f), "--out", str(out))
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], p.stderr
    assert not out.exists()


@pytest.mark.parametrize("value", ["coarse;", "#include \"x\"", "#codeStream", "$x", "a b", "{", "1e3;", "",
                                   float("nan"), float("inf"), None, (1.0, "2; #include"), [b"x"]])
def test_foam_dictionary_writer_refuses_non_data(value):
    """The last guard before a value reaches system/caseParameters: numbers and known words only."""
    with pytest.raises(DictionaryValueError):
        format_value("p", value)


def test_foam_dictionary_writer_accepts_data():
    assert format_value("p", 0.5) == "0.5" and format_value("p", 3) == "3"
    assert format_value("p", (1, 0.0, 2.5)) == "(1 0.0 2.5)" and format_value("p", "scotch") == "scotch"


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mps") / "run"
    p = run("mps", "run", "cylinder_sway_2d", "--dx", "0.03", "--t-end", "0.03", "--set", "time.output_interval=0",
            "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    return out


MPS_ARGS = [
    (["run", "--resume", "{tmp}/nonexistent"], 1, "no config.toml"),
    (["run", "--resume", "{run}"], 1, "no checkpoint"),  # written with checkpoint_interval = 0
    (["run", "--resume", "{run}", "--out", "{tmp}/x"], 2, "drop --out"),
    (["run", "--resume", "{run}", "--set", "mps.dx=0.02"], 2, "drop --set"),
    (["run", "cylinder_sway_2d", "--resume", "{run}"], 2, "drop case"),
    (["run", "cylinder_sway_2d"], 2, "needs a CASE and --out"),
    (["run", "cylinder_sway_2d", "--set", "output.checkpoint_interval=-1", "--out", "{tmp}/x"], 2,
     "output.checkpoint_interval"),
    (["run", "cylinder_sway_2d", "--set", "output.checkpoint_interval=\"0.1; rm\"", "--out", "{tmp}/x"], 2,
     "output.checkpoint_interval"),
    (["run", "cylinder_sway_2d", "--set", "fluid.rho=__import__('os')", "--out", "{tmp}/x"], 2, "fluid.rho"),
    (["run", "../cylinder_sway_2d", "--out", "{tmp}/x"], 2, "cannot read"),
    (["run", "cyl;inder", "--out", "{tmp}/x"], 2, "unknown case"),
]


@pytest.mark.parametrize("args, rc, words", MPS_ARGS, ids=[w for _, _, w in MPS_ARGS])
def test_mps_cli_rejects(args, rc, words, finished_run, tmp_path):
    before = {f.name: f.read_bytes() for f in finished_run.iterdir() if f.is_file()}
    p = run("mps", *[a.format(tmp=tmp_path, run=finished_run) for a in args], "--quiet")
    assert p.returncode == rc, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], p.stderr
    assert not (tmp_path / "x").exists()
    assert {f.name: f.read_bytes() for f in finished_run.iterdir() if f.is_file()} == before


FOAM_RESUME = [
    (["--resume", "{tmp}/nonexistent"], "no config.toml"),
    (["--resume", "{tmp}/never"], "interFoam never started"),  # a config.toml, no case/log.interFoam
    (["--resume", "{tmp}/never", "--t-end", "2"], "drop --t-end"),
    (["--resume", "{tmp}/never", "--out", "{tmp}/x"], "drop --out"),
    (["--resume", "{tmp}/badcfg"], "foam.res"),  # a config.toml carrying an injection attempt
    ([], "needs --out"),
]


@pytest.mark.parametrize("args, words", FOAM_RESUME, ids=[w for _, w in FOAM_RESUME])
def test_foam_resume_rejects(args, words, tmp_path):
    """Bad --resume targets are refused before OpenFOAM is looked for; nothing in them changes."""
    (tmp_path / "never").mkdir()
    (tmp_path / "never" / "config.toml").write_text('case = "cylinder_sway_2d"\n')
    (tmp_path / "badcfg" / "case").mkdir(parents=True)
    (tmp_path / "badcfg" / "config.toml").write_text('case = "cylinder_sway_2d"\n[foam]\nres = "coarse; #codeStream"\n')
    (tmp_path / "badcfg" / "case" / "log.interFoam").write_text("")
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    p = run("foam_cases", "run", *[a.format(tmp=tmp_path) for a in args])
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("foam_cases: error:") and words in lines[0], p.stderr
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before
