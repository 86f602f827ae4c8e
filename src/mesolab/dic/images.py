"""Reading images and choosing the matching colour component (Kozicki 2007, Eq. 3.1).

8- and 16-bit grey and RGB(A) images in PNG, TIFF, JPEG and BMP are read into float64
grey levels (0-255 for 8 bit, 0-65535 for 16 bit). Of a multi-page TIFF only the first
page is read. The channel used for matching is the
luminance Y of Eq. 3.1 by default; the red component and the "grey" mean (R+G+B)/3 are
the alternatives the thesis compares in Fig. 3.7 e, f.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.errors import InputError

CHANNELS = ("luminance", "red", "mean")
# Eq. 3.1 (ISO/TC42N 4378 TIFF/EP): Y = 0.2989 R + 0.5866 G + 0.1145 B.
LUMINANCE_WEIGHTS = (0.2989, 0.5866, 0.1145)
SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")


def to_channel(image: np.ndarray, channel: str = "luminance") -> np.ndarray:
    """Reduce a grey (H, W) or colour (H, W, 3|4) array to the matching component.

    Parameters
    ----------
    image : ndarray
        Grey levels (any numeric dtype); colour images have R, G, B first.
    channel : {"luminance", "red", "mean"}
        ``luminance``: Y of Eq. 3.1; ``red``: R; ``mean``: (R + G + B) / 3.
        Grey images are returned unchanged whatever the channel.

    Returns
    -------
    (H, W) float64 array of grey levels.
    """
    if channel not in CHANNELS:
        raise InputError(f"--channel must be one of {', '.join(CHANNELS)} (got {channel!r})")
    array = np.asarray(image)
    if array.ndim == 2:
        return array.astype(np.float64)
    if array.ndim != 3 or array.shape[2] < 3:
        raise InputError(f"image must be grey (H, W) or colour (H, W, 3|4) (got shape {array.shape})")
    rgb = array[..., :3].astype(np.float64)
    if channel == "red":
        return rgb[..., 0].copy()
    if channel == "mean":
        return rgb.mean(axis=2)
    r, g, b = LUMINANCE_WEIGHTS
    return r * rgb[..., 0] + g * rgb[..., 1] + b * rgb[..., 2]


def _decode(path: Path) -> np.ndarray:
    suffix = path.suffix.lower()
    if suffix in (".tif", ".tiff"):
        import tifffile

        # The first page only: a multi-page TIFF (a camera's burst, an exported stack)
        # read whole is an (N, H, W) array that would pass for an RGB image or a
        # picture N px high. The page's own tags, not the array's shape, say where
        # its samples are.
        with tifffile.TiffFile(path) as handle:
            page = handle.pages[0]
            array = page.asarray()
            if array.ndim == 3 and page.planarconfig == tifffile.PLANARCONFIG.SEPARATE:
                array = np.moveaxis(array, 0, -1)
            if array.ndim == 3 and page.photometric in (tifffile.PHOTOMETRIC.MINISBLACK,
                                                        tifffile.PHOTOMETRIC.MINISWHITE):
                array = array[..., 0]  # grey plus extra samples (alpha): the grey
        return array
    from PIL import Image

    with Image.open(path) as handle:
        handle.load()
        if handle.mode in ("P", "PA", "LA", "1", "CMYK", "YCbCr"):
            handle = handle.convert("RGB" if handle.mode != "LA" else "L")
        return np.asarray(handle)


def read_image(path: str | Path, channel: str = "luminance") -> np.ndarray:
    """Read one image file and return the matching component as float64 (H, W).

    Raises
    ------
    InputError
        If the file is missing, has an unsupported suffix or cannot be decoded.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"image file must exist (got {str(path)!r})")
    if path.suffix.lower() not in SUFFIXES:
        raise InputError(f"image must be one of {', '.join(SUFFIXES)} (got {str(path)!r})")
    try:
        array = _decode(path)
    except Exception as error:  # any decoder failure is the user's file, not our bug
        raise InputError(f"image must be a readable picture (got {str(path)!r}: "
                         f"{type(error).__name__})") from None
    if array.ndim not in (2, 3) or array.size == 0:
        raise InputError(f"image must be a 2-D grey or colour picture (got {str(path)!r} "
                         f"with shape {array.shape})")
    grey = to_channel(array, channel)
    if not np.all(np.isfinite(grey)):
        raise InputError(f"image must have finite grey levels (got {str(path)!r})")
    return grey


def write_image(path: str | Path, image: np.ndarray, bits: int = 8) -> None:
    """Write grey (H, W) or colour (H, W, 3) levels, rounded and clipped, as 8/16 bit."""
    if bits not in (8, 16):
        raise InputError(f"bits must be 8 or 16 (got {bits})")
    top = 255 if bits == 8 else 65535
    dtype = np.uint8 if bits == 8 else np.uint16
    data = np.clip(np.rint(image), 0, top).astype(dtype)
    path = Path(path)
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        tifffile.imwrite(path, data)
        return
    from PIL import Image

    Image.fromarray(data).save(path)
