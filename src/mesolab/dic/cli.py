"""``mesolab dic``: displacement and strain maps from a reference and deformed images.

The top-level CLI (:mod:`mesolab.cli`) adds ``--quiet`` and ``--threads`` and turns
:class:`mesolab.errors.InputError` into a one-line message and exit status 2. Every
input is validated (all images read, sizes compared, grid built) before anything is
written, so bad input never touches existing results. A folder that holds an earlier
run's results is refused unless ``--overwrite`` is given, as by every mesolab command;
with it, the earlier run's files are removed first, so the folder never mixes two runs.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from mesolab.errors import InputError
from mesolab.record.files import create_output_folder

EPILOG = """\
examples:
  mesolab dic ref.png def1.png def2.png --subset 31 --step 10 --method icgn --out dic
  mesolab dic ref.tif def.tif --method thesis --criterion pearson --interpolation sinc256
  mesolab dic ref.jpg frames/*.jpg --roi 100,200,1900,900 --mode incremental --out run

Outputs in --out: dic_NNN.csv (x,y,u,v in px; exx,eyy,exy; quality), dic_NNN_{u,v,exx,
eyy,exy}.png maps, dic_NNN.npz (all arrays with per-point flags) and summary.json.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``mesolab dic`` (``--quiet`` and ``--threads`` come from the top level)."""
    parser.epilog = EPILOG
    parser.add_argument("reference", metavar="REF", help="reference image (PNG, TIFF, JPEG, BMP)")
    parser.add_argument("deformed", metavar="DEF", nargs="+",
                        help="deformed images, numbered dic_001, dic_002, ... in this order")
    parser.add_argument("--subset", type=int, default=31, metavar="N",
                        help="subset size, odd, px (default 31)")
    parser.add_argument("--step", type=int, default=10, metavar="N",
                        help="grid step between subset centres, px (default 10)")
    parser.add_argument("--method", default="icgn", choices=("icgn", "thesis"),
                        help="icgn: IC-GN, affine subsets, bicubic B-spline (default); "
                             "thesis: integer search + correlation-peak interpolation (Sect. 3.2)")
    # No defaults here: None tells run() the option was not given, so that one given
    # with --method icgn (which has neither) is refused rather than ignored.
    parser.add_argument("--criterion", default=None, choices=("pearson", "r1"),
                        help="thesis method only: Pearson R2 (Eq. 3.3, default) or R1 (Eq. 3.2)")
    parser.add_argument("--interpolation", default=None, choices=("sinc256", "spline36"),
                        help="thesis method only: peak interpolation, Eq. 3.5 (default) or "
                             "Eq. 3.4")
    parser.add_argument("--channel", default="luminance", choices=("luminance", "red", "mean"),
                        help="colour component matched: Y of Eq. 3.1 (default), R or (R+G+B)/3")
    parser.add_argument("--roi", default=None, metavar="x0,y0,x1,y1",
                        help="region of interest, px, x1/y1 exclusive (default: whole image)")
    parser.add_argument("--search", type=int, default=8, metavar="N",
                        help="integer search radius around the initial guess, px (default 8)")
    parser.add_argument("--window", type=int, default=5, metavar="N",
                        help="strain plane-fit window, odd, grid points (default 5)")
    parser.add_argument("--strain", default="small", choices=("small", "green-lagrange"),
                        help="strain measure (default small)")
    parser.add_argument("--mode", default="reference", choices=("reference", "incremental"),
                        help="correlate each image to the reference, or image to image and "
                             "accumulate (default reference)")
    parser.add_argument("--min-quality", type=float, default=None, metavar="C",
                        help="flag points whose correlation is below C (default 0.9 icgn, "
                             "0.5 thesis)")
    parser.add_argument("--no-maps", action="store_true", help="skip the PNG maps")
    parser.add_argument("--out", default="dic", metavar="DIR", help="output folder (default dic)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results of an earlier run in --out (other files "
                             "there are kept)")


# The files a run writes (numbered per deformed image, maps and unfinished ``.part``
# files included) and its summary.
RESULT_FILE = re.compile(r"(dic_\d{3,}(\.csv|\.npz|_(u|v|exx|eyy|exy)\.png)|summary\.json)(\.part)?")


def previous_results(out: Path, keep: list[str] = ()) -> list[Path]:
    """The files of an earlier ``mesolab dic`` run in ``out`` (sorted; none if ``out``
    does not exist), leaving out the files in ``keep`` (this run's input images)."""
    if not out.is_dir():
        return []
    inputs = {Path(name).resolve() for name in keep}
    return [path for path in sorted(out.iterdir())
            if path.is_file() and RESULT_FILE.fullmatch(path.name)
            and path.resolve() not in inputs]


def _progress(total: int, quiet: bool):
    from tqdm import tqdm

    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, unit="image", desc="dic", disable=disable, file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Validate everything, then correlate every deformed image and write the outputs."""
    from mesolab.dic.analysis import Settings, analyse_sequence
    from mesolab.dic.grid import make_grid, parse_roi
    from mesolab.dic.images import read_image
    from mesolab.dic.output import image_record, write_csv, write_maps, write_npz, write_summary

    started = time.perf_counter()
    for option, value in (("--criterion", args.criterion), ("--interpolation", args.interpolation)):
        if value is not None and args.method != "thesis":
            raise InputError(f"{option} applies to --method thesis only; IC-GN uses ZNSSD and "
                             f"a bicubic B-spline (got {option} {value} with --method "
                             f"{args.method})")
    defaults = Settings()
    roi = parse_roi(args.roi) if args.roi is not None else None
    settings = Settings(subset=args.subset, step=args.step, method=args.method,
                        criterion=args.criterion or defaults.criterion,
                        interpolation=args.interpolation or defaults.interpolation,
                        channel=args.channel, roi=roi, search=args.search, window=args.window,
                        strain=args.strain, mode=args.mode,
                        min_quality=args.min_quality).validate()
    reference = read_image(args.reference, settings.channel)
    grid = make_grid(reference.shape, settings.subset, settings.step, settings.roi)
    # Read every deformed image once up front: a missing, unreadable or mis-sized file
    # must fail before anything is written.
    for name in args.deformed:
        shape = read_image(name, settings.channel).shape
        if shape != reference.shape:
            raise InputError(f"deformed image must have the reference's size {reference.shape[1]}x"
                             f"{reference.shape[0]} px (got {shape[1]}x{shape[0]} for {name!r})")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out must be a folder (got the file {str(out)!r})")
    inputs = [args.reference, *args.deformed]
    earlier = previous_results(out, inputs)
    if earlier and not getattr(args, "overwrite", False):
        raise InputError(f"--out {str(out)!r} already holds results ({earlier[0].name}); use "
                         "--overwrite to replace them, or another folder")
    create_output_folder(out)
    # --overwrite replaces the earlier run's files, all of them: overwritten one by one,
    # a shorter sequence, --no-maps or an interrupted run would leave its dic_NNN files
    # beside the new ones with nothing to tell them apart (other files are kept)
    for path in earlier:
        path.unlink()
    quiet = bool(getattr(args, "quiet", False))
    summary = {"mesolab_dic": 1, "reference": str(args.reference),
               "deformed": [str(d) for d in args.deformed], "settings": settings.as_dict(),
               "grid": {"nx": int(grid.shape[1]), "ny": int(grid.shape[0]),
                        "points": int(grid.shape[0] * grid.shape[1])},
               "strain_gauge_px": (settings.window - 1) * settings.step + settings.subset,
               "images": []}
    # Written before the first image, so that an interrupted run leaves a folder whose
    # summary lists exactly the images it holds.
    write_summary(out / "summary.json", summary)
    images = (read_image(name, settings.channel) for name in args.deformed)
    with _progress(len(args.deformed), quiet) as bar:
        for result, source in zip(analyse_sequence(reference, images, settings), args.deformed, strict=False):
            stem = out / f"dic_{result.index:03d}"
            write_csv(stem.with_suffix(".csv"), result)
            write_npz(stem.with_suffix(".npz"), result)
            files = [stem.name + ".csv", stem.name + ".npz"]
            if not args.no_maps:
                files += write_maps(stem, result, reference)
            summary["images"].append(image_record(result, str(source), files))
            summary["wall_time_s"] = round(time.perf_counter() - started, 3)
            write_summary(out / "summary.json", summary)
            bar.update(1)
    if not quiet:
        valid = sum(r["valid_points"] for r in summary["images"])
        total = sum(r["points"] for r in summary["images"])
        print(f"mesolab dic: {len(args.deformed)} image(s), {valid}/{total} good points, "
              f"results in {out}/", file=sys.stderr)
    return 0
