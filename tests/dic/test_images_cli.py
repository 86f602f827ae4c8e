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


def test_multipage_tiff_reads_the_first_page(tmp_path, rng):
    """A grey stack of N pages used to be read whole: 2 pages gave a "picture" 2 px
    high, 3 pages were mixed by Eq. 3.1 as if they were R, G and B."""
    import tifffile

    pages = rng.integers(0, 255, size=(3, 12, 16)).astype(np.uint8)
    for count in (2, 3):
        path = tmp_path / f"stack{count}.tif"
        tifffile.imwrite(path, pages[:count], photometric="minisblack")
        grey = read_image(path)
        assert grey.shape == (12, 16)
        assert np.array_equal(grey, pages[0])
    alpha = tmp_path / "grey_alpha.tif"
    tifffile.imwrite(alpha, np.dstack([pages[0], np.full((12, 16), 255, np.uint8)]),
                     photometric="minisblack", extrasamples=["unassalpha"])
    assert np.array_equal(read_image(alpha), pages[0])
    planar = tmp_path / "planar_rgb.tif"
    tifffile.imwrite(planar, pages, photometric="rgb", planarconfig="separate")
    assert np.allclose(read_image(planar, "red"), pages[0])
    assert np.allclose(read_image(planar, "mean"), pages.mean(axis=0))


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


def test_cli_rerun_is_refused_without_overwrite_and_leaves_no_earlier_results_with_it(
        image_files, tmp_path, capsys):
    """A rerun into the same folder used to overwrite file by file: it kept the earlier
    run's dic_002.* and, with --no-maps, its dic_001_*.png maps beside the new
    dic_001.csv. Now it is refused, as by the other commands, unless --overwrite, which
    removes the earlier run's files (and only those) first."""
    out = tmp_path / "out"
    f = image_files
    common = ["--subset", "21", "--step", "12", "--out", str(out), "--quiet"]
    assert main(["dic", str(f / "ref.png"), str(f / "def1.png"), str(f / "def2.png"),
                 *common]) == 0
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    assert main(["dic", str(f / "ref.png"), str(f / "ref.png"), "--no-maps", *common]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"mesolab dic: error: --out {str(out)!r} already holds results "
                   "(dic_001.csv); use --overwrite to replace them, or another folder"]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main(["dic", str(f / "ref.png"), str(f / "ref.png"), "--no-maps", "--overwrite",
                 *common]) == 0
    # IC-GN reads neither thesis option: the summary records none
    settings = json.loads((out / "summary.json").read_text())["settings"]
    assert settings["method"] == "icgn"
    assert settings["criterion"] is None and settings["interpolation"] is None
    assert sorted(p.name for p in out.iterdir()) == ["dic_001.csv", "dic_001.npz", "notes.txt",
                                                     "summary.json"]
    data = np.load(out / "dic_001.npz")
    assert np.nanmax(np.abs(data["u"])) < 1e-3  # the reference against itself
    summary = json.loads((out / "summary.json").read_text())
    assert [i["files"] for i in summary["images"]] == [["dic_001.csv", "dic_001.npz"]]


@pytest.mark.parametrize("extra", [["--criterion", "r1"], ["--interpolation", "spline36"]])
def test_cli_refuses_thesis_options_with_icgn(image_files, tmp_path, capsys, extra):
    """--criterion and --interpolation used to be accepted with IC-GN and ignored."""
    out = tmp_path / "out"
    code = main(["dic", str(image_files / "ref.png"), str(image_files / "def1.png"),
                 "--out", str(out)] + extra)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"{extra[0]} applies to --method thesis only" in err[0]
    assert f"got {extra[0]} {extra[1]} with --method icgn" in err[0]
    assert not out.exists()
