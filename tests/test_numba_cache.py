"""The Numba cache folder follows the package source (see mesolab._numba_cache)."""

import os
import subprocess
import sys

import numba
import pytest

from mesolab import _numba_cache


def test_cache_folder_is_named_after_the_source_hash():
    if os.environ.get("NUMBA_CACHE_DIR"):
        assert _numba_cache.CACHE_DIR is None
        return
    assert _numba_cache.CACHE_DIR is not None
    assert _numba_cache.CACHE_DIR.name == f"numba-{_numba_cache.SOURCE_HASH}"
    assert numba.config.CACHE_DIR == str(_numba_cache.CACHE_DIR)
    # a fresh process agrees with the hash of the sources as they are now
    code = ("from mesolab import _numba_cache as c; "
            "print(c.CACHE_DIR.name == 'numba-' + c.source_hash())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "True"


def test_hash_changes_with_any_source_file(tmp_path, monkeypatch):
    package = tmp_path / "package"
    (package / "sub").mkdir(parents=True)
    (package / "a.py").write_text("x = 1\n")
    (package / "sub" / "b.py").write_text("y = 2\n")
    monkeypatch.setattr(_numba_cache, "PACKAGE", package)
    first = _numba_cache.source_hash()
    (package / "sub" / "b.py").write_text("y = 3\n")
    assert _numba_cache.source_hash() != first


def test_user_cache_dir_is_respected(tmp_path):
    chosen = tmp_path / "mine"
    code = ("import mesolab, numba; from mesolab import _numba_cache; "
            "print(_numba_cache.CACHE_DIR, numba.config.CACHE_DIR)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "NUMBA_CACHE_DIR": str(chosen)}, check=True)
    assert out.stdout.split() == ["None", str(chosen)]


def _kernel_code_lines():
    """(file, line number, code) of every kernel module's code lines (comments cut)."""
    import pathlib

    package = pathlib.Path(_numba_cache.__file__).parent
    for path in sorted(package.rglob("_*.py")):
        if not (path.name.startswith("_kernels") or path.name.startswith("_springs")):
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if code.strip():
                yield path.name, number, code


def test_no_kernel_sizes_anything_by_the_thread_count_it_was_compiled_with():
    """Numba freezes ``numba.config`` values into compiled code, and the cache does not
    tell thread counts apart: a spring pass that sized per-thread scratch by
    ``numba.config.NUMBA_NUM_THREADS``, cached by a one-thread process (``NUMBA_NUM_THREADS=1``
    in its environment), wrote past it when a two-thread process loaded it (heap corruption,
    2026-12-14). Kernels must not read the thread count at all."""
    offending = [f"{name}:{number}" for name, number, code in _kernel_code_lines()
                 if "NUMBA_NUM_THREADS" in code or "get_thread_id" in code]
    assert offending == []


@pytest.mark.validation
def test_a_cache_written_by_one_thread_serves_two_threads(tmp_path):
    """The kernels cached by a NUMBA_NUM_THREADS=1 process run in a two-thread process
    from that cache and give the same 2D and 3D lattices, bit for bit."""
    code = ("import numpy as np, numba\n"
            "from mesolab.lattice.bench import lattice_case\n"
            "out = []\n"
            "for dim, size, cell in ((2, (0.03, 0.03), 0.002), (3, (0.02,) * 3, 0.004)):\n"
            "    lattice, _ = lattice_case(dim, size, cell)\n"
            "    lattice.threads.fixed = numba.config.NUMBA_NUM_THREADS\n"
            "    lattice.advance(300)\n"
            "    out.append(lattice.state.position.tobytes().hex())\n"
            "print(numba.config.NUMBA_NUM_THREADS, *out)\n")
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env={**environment, "NUMBA_NUM_THREADS": threads}, timeout=900)
            for threads in ("1", "2")]
    assert [r.returncode for r in runs] == [0, 0], [r.stderr[-2000:] for r in runs]
    one, two = (r.stdout.split() for r in runs)
    assert (one[0], two[0]) == ("1", "2")
    assert one[1:] == two[1:]
