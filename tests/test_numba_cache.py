"""The Numba cache folder follows the package source (see mesolab._numba_cache)."""

import os
import subprocess
import sys

import numba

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
