"""Image reading, channels (Eq. 3.1) and the ``mesolab dic`` command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from mesolab.cli import main
from mesolab.dic import synthetic
from mesolab.dic.images import read_image, to_channel, write_image
from mesolab.errors import InputError


def test_luminance_is_eq_3_1():
    rgb = np.array([[[255, 0, 0], [0, 255, 0], [0, 0, 255], [10, 20, 30]]], dtype=np.uint8)
    y = to_channel(rgb)
    assert np.allclose(y[0], [0.2989 * 255, 0.5866 * 255, 0.1145 * 255,
                              0.2989 * 10 + 0.5866 * 20 + 0.1145 * 30])
    assert np.allclose(to_channel(rgb, "red")[0], [255, 0, 0, 10])
    assert np.allclose(to_channel(rgb, "mean")[0], [85, 85, 85, 20])
    with pytest.raises(InputError, match="--channel"):
        to_channel(rgb, "green")


@pytest.mark.parametrize("suffix,bits,colour", [(".png", 8, False), (".png", 16, False),
                                                (".png", 8, True), (".tif", 16, False),
                                                (".tif", 16, True), (".bmp", 8, True),
                                                (".jpg", 8, False)])
def test_read_formats(tmp_path, rng, suffix, bits, colour):
    top = 2 ** bits - 1
    data = rng.integers(0, top, size=(12, 16, 3) if colour else (12, 16))
    path = tmp_path / f"image{suffix}"
    write_image(path, data, bits=bits)
    grey = read_image(path, "red")
    expected = data[..., 0] if colour else data
    tolerance = 40 if suffix == ".jpg" else 0  # JPEG is lossy
    assert grey.shape == (12, 16) and grey.dtype == np.float64
    assert np.mean(np.abs(grey - expected)) <= tolerance


def test_read_errors(tmp_path):
    with pytest.raises(InputError, match="must exist"):
        read_image(tmp_path / "missing.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(InputError, match="readable"):
        read_image(bad)


@pytest.fixture(scope="module")
def image_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("images")
    shape = (96, 128)
    pattern = synthetic.SpecklePattern(shape, size=4.0, seed=11)
    grey = synthetic.render(pattern, shape)
    write_image(folder / "ref.png", synthetic.colour_speckle(grey))
    for k, strain in enumerate((0.005, 0.01), start=1):
        image = synthetic.render(pattern, shape, synthetic.uniform_strain(strain, 0, 0, (64, 48)))
        write_image(folder / f"def{k}.png", synthetic.colour_speckle(image))
    write_image(folder / "small.png", grey[:50, :50])
    return folder


@pytest.mark.parametrize("method", ["icgn", "thesis"])
def test_cli_writes_results(image_files, tmp_path, method):
    out = tmp_path / "out"
    f = image_files
    code = main(["dic", str(f / "ref.png"), str(f / "def1.png"), str(f / "def2.png"),
                 "--subset", "21", "--step", "6", "--method", method, "--out", str(out),
                 "--quiet"] + (["--no-maps"] if method == "thesis" else []))
    assert code == 0
    with open(out / "dic_002.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["x", "y", "u", "v", "exx", "eyy", "exy", "quality"]
    exx = np.array([float(r["exx"]) for r in rows])
    assert abs(np.nanmedian(exx) - 0.01) < 3e-4
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["method"] == method
    assert summary["strain_gauge_px"] == 4 * 6 + 21
    assert [i["index"] for i in summary["images"]] == [1, 2]
    assert all(i["seconds"] > 0 for i in summary["images"])
    if method == "icgn":
        for name in ("u", "v", "exx", "eyy", "exy"):
            assert (out / f"dic_001_{name}.png").stat().st_size > 1000
        data = np.load(out / "dic_001.npz")
        assert set(data["flags"].ravel()) <= {0, 3}


def test_cli_incremental_matches_reference(image_files, tmp_path):
    f = image_files
    results = {}
    for mode in ("reference", "incremental"):
        out = tmp_path / mode
        assert main(["dic", str(f / "ref.png"), str(f / "def1.png"), str(f / "def2.png"),
                     "--subset", "21", "--step", "8", "--mode", mode, "--no-maps",
                     "--out", str(out), "--quiet"]) == 0
        results[mode] = np.load(out / "dic_002.npz")
    a, b = results["reference"]["u"], results["incremental"]["u"]
    both = np.isfinite(a) & np.isfinite(b)
    assert both.mean() > 0.5
    assert np.max(np.abs(a[both] - b[both])) < 0.02


@pytest.mark.parametrize("extra,message", [
    (["--subset", "4"], "--subset must be an odd integer >= 5 px (got 4)"),
    (["--subset", "201"], "--subset must fit"),
    (["--step", "0"], "--step must be an integer >= 1"),
    (["--roi", "0,0,500,50"], "--roi must satisfy"),
    (["--roi", "1,2,3"], "--roi must be four integers"),
    (["--window", "4"], "--window must be an odd integer"),
    (["--search", "0"], "--search must be"),
])
def test_cli_bad_options_exit_2_without_writing(image_files, tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    code = main(["dic", str(image_files / "ref.png"), str(image_files / "def1.png"),
                 "--out", str(out)] + extra)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()


def test_cli_bad_files_never_touch_existing_results(image_files, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "dic_001.csv").write_text("keep me")
    f = image_files
    (f / "notes.txt").write_text("not an image")
    for deformed, message in ((f / "missing.png", "must exist"),
                              (f / "small.png", "reference's size"),
                              (f / "notes.txt", "must be one of")):
        code = main(["dic", str(f / "ref.png"), str(f / "def1.png"), str(deformed),
                     "--out", str(out)])
        assert code == 2
        assert message in capsys.readouterr().err
        assert (out / "dic_001.csv").read_text() == "keep me"
        assert sorted(p.name for p in out.iterdir()) == ["dic_001.csv"]
