"""Numba's on-disk cache, keyed on the source of the whole package.

Numba invalidates a cached kernel only when its own file changes. A kernel that calls or
inlines a kernel of another file (``_kernels3d.run_steps`` calls ``_springs3d``'s
spring pass; every beam pass inlines ``_kernels2d``'s fracture checks) keeps stale
machine code when only that other file changes - code built for another scratch layout,
which corrupted memory in a 3D run during development. mesolab therefore points Numba's
cache at a folder named after a hash of all of its source files: any change to mesolab
compiles every kernel once more, and a cache never mixes two versions.

The folder is ``$XDG_CACHE_HOME/mesolab/numba-<hash>`` (default ``~/.cache``); folders of
other versions unused for a week are removed (not at once: two checkouts may be in use
side by side). ``NUMBA_CACHE_DIR``, when set, is respected as it is.
Imported by ``mesolab/__init__.py`` before any kernel module, because Numba picks the
cache folder of a function when it is decorated.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

import numba

PACKAGE = Path(__file__).resolve().parent
#: Cache folders of other source versions older than this are removed, s.
STALE_AFTER = 7 * 24 * 3600.0


def source_hash() -> str:
    """SHA-256 (16 hex digits) of every ``.py`` file of the package, path and content."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def configure() -> Path | None:
    """Set ``numba.config.CACHE_DIR`` to this source's folder; the folder, or None when
    the user chose one (``NUMBA_CACHE_DIR``) or no cache folder can be written."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mesolab"
    folder = base / f"numba-{SOURCE_HASH}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".writable"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return None  # Numba falls back to its own locations (next to the sources)
    folder.touch()  # marks it as in use
    for old in base.glob("numba-*"):
        try:
            unused = time.time() - old.stat().st_mtime
        except OSError:
            continue
        if old != folder and unused > STALE_AFTER:
            shutil.rmtree(old, ignore_errors=True)
    numba.config.CACHE_DIR = str(folder)
    return folder


#: The source hash at import (the cache folder's name).
SOURCE_HASH = source_hash()
CACHE_DIR = configure()
