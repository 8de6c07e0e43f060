"""Keep numba's on-disk cache honest about inlined dependencies.

numba keys a cached function on its own source file's timestamp only.  The CPU loops of
:mod:`cpu_kernels` inline the bodies of :mod:`bodies`, which inline the formulas of
:mod:`mps.physics.kernels`: an edit of either (or a ``git pull`` that changes only them) would let
the loops load stale machine code and run the old physics silently.  Measured: an edit of a body's
coefficient changed nothing in a run until ``__pycache__`` was cleared.

:func:`drop_stale` keeps a digest of the dependencies beside the module's cache files and deletes
those cache files when the digest changes, before numba first looks at them (it reads the cache
lazily, at the first call).  Only the default cache location (``__pycache__`` next to the module)
is handled; with ``NUMBA_CACHE_DIR`` set, clear that folder after editing the kernels.
"""
from __future__ import annotations

import hashlib
from pathlib import Path


def drop_stale(module_file: str, deps: list[Path]) -> bool:
    """Delete ``module_file``'s numba cache files if the digest of ``deps`` (and of the module
    itself) differs from the one stored with them.  Returns True when files were dropped."""
    here = Path(module_file)
    cache = here.parent / "__pycache__"
    h = hashlib.sha256()
    for p in [here, *deps]:
        h.update(p.read_bytes())
    digest = h.hexdigest()
    stamp = cache / f"{here.stem}.deps-sha256"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    dropped = False
    for f in list(cache.glob(f"{here.stem}.*.nbi")) + list(cache.glob(f"{here.stem}.*.nbc")):
        try:
            f.unlink()
            dropped = True
        except OSError:
            pass
    try:
        cache.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(".tmp")
        tmp.write_text(digest)
        tmp.replace(stamp)
    except OSError:  # a read-only install: numba will not write a cache there either
        pass
    return dropped
