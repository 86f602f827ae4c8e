"""An output folder that cannot be created is bad input: one line, exit status 2.

Before 2026-12-17 every command created ``--out`` with a bare ``mkdir`` and ended in an
``OSError`` traceback (exit status 1) when the place could not hold it. A regular file
on the path stands in for such a place here: the tests run as any user, root included.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mesolab.cli import main
from mesolab.dic.images import write_image
from mesolab.errors import InputError
from mesolab.record.files import create_output_folder

ROOT = Path(__file__).resolve().parents[1]


def _blocked(tmp_path: Path) -> Path:
    (tmp_path / "a_file").write_text("in the way\n")
    return tmp_path / "a_file" / "out"


def _images(tmp_path: Path) -> list[str]:
    pattern = np.random.default_rng(3).integers(0, 255, size=(64, 64))
    for name in ("ref.png", "def.png"):
        write_image(tmp_path / name, pattern)
    return [str(tmp_path / "ref.png"), str(tmp_path / "def.png")]


COMMANDS = {
    "run": lambda tmp: ["run", str(ROOT / "examples" / "tension_2d.toml")],
    "demo": lambda tmp: ["demo"],
    "verify": lambda tmp: ["verify", "--quick", "--only", "bending"],
    "silo": lambda tmp: ["silo", str(ROOT / "examples" / "silo" / "mass_flow.toml")],
    "dic": lambda tmp: ["dic", *_images(tmp), "--subset", "15", "--step", "16"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_output_folder_that_cannot_be_created_exits_2_with_one_line(command, tmp_path,
                                                                        capsys):
    out = _blocked(tmp_path)
    assert main([*COMMANDS[command](tmp_path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert error == (f"mesolab {command}: error: --out {str(out)!r} cannot be created "
                     "(Not a directory)")
    assert not out.exists()


def test_create_output_folder_makes_parents_and_accepts_an_existing_folder(tmp_path):
    out = tmp_path / "deep" / "er"
    create_output_folder(out)
    create_output_folder(out)
    assert out.is_dir()
    with pytest.raises(InputError, match="--store"):
        create_output_folder(_blocked(tmp_path), "--store")
