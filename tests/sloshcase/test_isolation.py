"""The layering of issue 10 part 2: sloshcase imports no solver (nor numba/numpy), foam_cases does
not import mps, mps does not import foam_cases, compare imports neither.  Each package is imported,
with every module in it, in a fresh interpreter, and sys.modules is checked afterwards."""
import json
import subprocess
import sys

import pytest

PROBE = """
import importlib, json, pkgutil, sys
pkg = importlib.import_module({pkg!r})
names = [pkg.__name__]
for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
    if m.name in {skip!r} or m.name.endswith(".__main__"):  # __main__ would run the tool
        continue
    importlib.import_module(m.name)
    names.append(m.name)
print(json.dumps({{"imported": names, "loaded": sorted({{k.split(".")[0] for k in sys.modules}})}}))
"""


def _loaded(pkg, skip=()):
    p = subprocess.run([sys.executable, "-c", PROBE.format(pkg=pkg, skip=list(skip))], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("pkg, forbidden, skip", [
    ("sloshcase", {"mps", "foam_cases", "compare", "numba", "numpy"}, ()),
    ("foam_cases", {"mps", "compare", "numba"}, ()),
    # the GPU benchmark needs numba-cuda; it is a script, not part of the layering
    ("mps", {"foam_cases", "compare"}, ("mps.bench_gpu",)),
    ("compare", {"mps", "foam_cases", "numba"}, ()),
])
def test_package_imports_no_forbidden_module(pkg, forbidden, skip):
    r = _loaded(pkg, skip)
    assert len(r["imported"]) >= 5, r["imported"]  # the walk did import the package's modules
    assert not forbidden & set(r["loaded"]), sorted(forbidden & set(r["loaded"]))
    if pkg != "sloshcase":
        assert "sloshcase" in r["loaded"]  # each one stands on the shared package
