"""mps.backends.jitcache: numba's cache of a module is dropped when an inlined dependency changes
(numba itself keys on the module's own file: an edited body ran stale machine code)."""
from mps.backends.jitcache import drop_stale


def test_cache_files_go_when_a_dependency_changes_and_stay_otherwise(tmp_path):
    mod, dep = tmp_path / "loops.py", tmp_path / "bodies.py"
    mod.write_text("# loops\n")
    dep.write_text("K = 1.0\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def fake_cache():
        for name in ("loops.f-10.py311.nbi", "loops.f-10.py311.1.nbc", "other.g-3.py311.nbi"):
            (cache / name).write_text("x")

    fake_cache()
    assert drop_stale(str(mod), [dep]) is True  # no digest yet: dropped
    assert sorted(p.name for p in cache.glob("*.nb?")) == ["other.g-3.py311.nbi"]  # another module's stay
    fake_cache()
    assert drop_stale(str(mod), [dep]) is False  # unchanged: kept
    assert len(list(cache.glob("loops.*.nb?"))) == 2
    dep.write_text("K = 0.5\n")  # the body's coefficient edited
    assert drop_stale(str(mod), [dep]) is True
    assert not list(cache.glob("loops.*.nb?"))
