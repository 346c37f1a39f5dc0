"""Keep numba's on-disk cache of the package's kernels in step with their sources.

Numba keys a cached kernel on its own file only, and inlines other files' kernels and
constants into it: after a change of :mod:`drill_env.dynamics.kernels` (a new packed
parameter, say) the env step kernel would load stale machine code, with the old offsets,
and read the wrong parameters. It does not fail: the simulation runs on garbage (a bit
speed of 1e15 rad/s after one step). So ``import drill_env`` checks a hash over every
source of the package (about 2 ms) and drops the whole cache when it changed, as after a
``git pull`` of an editable install; ``python -m drill_env compile`` does the same first.
Standard library only: every process that imports the package pays it.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["clear_stale_cache"]

_STAMP = ".kernel-sources"
"""File (in ``drill_env/__pycache__``) holding the hash of the sources the cache was compiled from."""


def _package() -> Path:
    return Path(__file__).resolve().parent


def clear_stale_cache() -> bool:
    """Drop the package's numba cache when any of its sources changed since it was compiled.

    Returns whether anything was dropped. With ``NUMBA_CACHE_DIR`` set the cache lives
    elsewhere and is left alone; in an install the user cannot write to, nothing is
    cached there either, and nothing is dropped.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    root = _package()
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    stamp = root / "__pycache__" / _STAMP
    current = digest.hexdigest()
    try:
        if stamp.read_text().strip() == current:
            return False
    except OSError:
        pass  # no stamp yet: a cache from before the check, or none
    dropped = False
    try:
        for pattern in ("*.nbi", "*.nbc"):
            for path in root.rglob(f"__pycache__/{pattern}"):
                path.unlink(missing_ok=True)
                dropped = True
        stamp.parent.mkdir(exist_ok=True)
        # through a file of this process's own and a rename: processes importing at once each write it whole
        partial = stamp.with_name(f"{_STAMP}.{os.getpid()}")
        partial.write_text(current + "\n")
        os.replace(partial, stamp)
    except OSError:
        return dropped
    return dropped
