"""Surface strain maps of a simulated specimen on a DIC-like grid (Fig. 5.31).

The thesis sets the strain fields of the lattice beside those measured by DIC on the
specimen surface (Fig. 5.31). This module turns a lattice state (initial node positions
and their current displacements; in 3D the nodes of one face) into what the DIC module
would report for a photograph of that face, and writes it in the DIC module's own files
(``mesolab.dic.output``: ``.csv``, ``.npz`` and optionally the PNG maps), so that
simulated and measured maps are read and drawn by one piece of code.

The face as a camera image
--------------------------
The face is seen from outside (in 2D from +z): ``right`` and ``up`` are unit vectors in
the face (:data:`FACES`); a virtual camera of ``pixel_size`` m/px covers the face's
bounding box with its top-left pixel at the top-left corner. Coordinates then follow the
DIC convention: x (columns) to the right, y (rows) **downwards**, pixel i covers
[i - 0.5, i + 0.5) px. Hence ``u = U.right / pixel_size`` and ``v = -U.up / pixel_size``
(px), exx and eyy are the strains along ``right`` and ``up``, and exy has the sign a
DIC of a photograph gives (y down): ``exy = -(dU_r/dX_up + dU_up/dX_r) / 2``.

Displacement at a grid point
----------------------------
As an affine-subset DIC (IC-GN) measures the displacement of a subset's centre from the
motion of the whole subset, the displacement of a grid point is the least-squares
affine fit ``u ~ a + b dx + c dy`` (and the same for v) to the displacements of the
face nodes inside the square subset of ``subset`` px around it. The fit is exact for any
affine field; across a crack it averages the jump over the subset, as a DIC does.
Points whose subset holds fewer than ``min_nodes`` nodes (e.g. inside a notch) are
flagged ``outside_image``, a degenerate node layout ``no_texture``; both are NaN.

Strain
------
Strains come from :func:`mesolab.dic.strain.compute_strain` (plane fits over
``window x window`` grid points, small or Green-Lagrange strain), the same function the
DIC module uses, so the virtual strain gauge is ``(window - 1) step + subset`` px for
both.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from mesolab.dic import flags as flag_codes
from mesolab.dic.analysis import PairResult
from mesolab.dic.grid import DisplacementField, make_grid
from mesolab.dic.strain import MEASURES, compute_strain
from mesolab.errors import InputError

#: In-plane unit vectors (right, up) of each face, seen from outside the specimen.
FACES = {
    "x-": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "x+": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "y-": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "y+": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "z-": ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "z+": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
}
#: Default face of a 3D specimen: the front face y = min.
DEFAULT_FACE = "y-"
#: Default subset size in grid spacings (the DIC default is 31 px at a 10 px step).
SUBSET_PER_SPACING = 3.0
#: Default pixel size: this many pixels per grid spacing (the DIC default step).
PIXELS_PER_SPACING = 10


@dataclass
class SurfaceStrainMap:
    """Displacement and strain maps of one specimen face in DIC form.

    Attributes
    ----------
    result : mesolab.dic.PairResult
        Grid (px), displacements u, v (px), per-point flags and affine parameters, and
        the strain field (dimensionless), exactly as a DIC run returns them.
    pixel_size : float
        Size of one pixel of the virtual camera, m/px.
    origin : (2,) ndarray
        Face coordinates (right, up) of the image's top-left corner, m.
    basis : (2, dim) ndarray
        Unit vectors ``right`` and ``up`` in specimen coordinates.
    face : str or None
        Face of a 3D specimen (``FACES``), None in 2D.
    image_shape : (int, int)
        Height and width of the virtual image, px.
    nodes : (ny, nx) ndarray of int
        Face nodes inside each point's subset.
    info : dict
        Settings echoed into the records.
    """

    result: PairResult
    pixel_size: float
    origin: np.ndarray
    basis: np.ndarray
    face: str | None
    image_shape: tuple[int, int]
    nodes: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def x(self) -> np.ndarray:
        """Face coordinate along ``right`` of every grid column, m."""
        return self.origin[0] + (self.result.displacement.grid.xs + 0.5) * self.pixel_size

    @property
    def y(self) -> np.ndarray:
        """Face coordinate along ``up`` of every grid row, m (rows run downwards)."""
        return self.origin[1] - (self.result.displacement.grid.ys + 0.5) * self.pixel_size


def _positive(name: str, value) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not (np.isfinite(number) and number > 0):
        raise InputError(f"{name} must be a finite number > 0 m (got {value!r})")
    return number


def face_nodes(initial_position: np.ndarray, face: str, depth: float | None = None
               ) -> np.ndarray:
    """Indices of the nodes on a face of a 3D specimen.

    Parameters
    ----------
    initial_position : ndarray, shape (N, 3)
        Initial node positions, m.
    face : str
        One of :data:`FACES` ("y-" is the front face y = min).
    depth : float, optional
        Nodes within this distance of the face plane are taken, m. Default: half the
        median nearest-node distance (mesolab's specimens snap their surface nodes onto
        the faces, so this takes the surface layer and no interior layer).

    Returns
    -------
    ndarray of int64
    """
    position = np.asarray(initial_position, dtype=np.float64)
    if face not in FACES:
        raise InputError(f"face must be one of {', '.join(FACES)} (got {face!r})")
    axis = "xyz".index(face[0])
    coordinate = position[:, axis]
    plane = coordinate.min() if face[1] == "-" else coordinate.max()
    if depth is None:
        distance, _ = cKDTree(position).query(position, k=2)
        depth = 0.5 * float(np.median(distance[:, 1]))
    depth = _positive("depth", depth)
    return np.flatnonzero(np.abs(coordinate - plane) <= depth)


def _affine_fit(px, py, pu, pv, centres_x, centres_y, half, min_nodes):
    """Least-squares affine fits of (u, v) over the nodes within a square of half-width
    ``half`` px of every centre; returns parameters (n, 6), node counts and flags."""
    count = centres_x.size
    nodes_tree = cKDTree(np.column_stack((px, py)))
    centre_tree = cKDTree(np.column_stack((centres_x, centres_y)))
    # every (point, node) pair with the node inside the square subset (p = inf: the
    # Chebyshev distance); the "ndarray" output keeps pairs at distance 0
    pairs = centre_tree.sparse_distance_matrix(nodes_tree, half, p=np.inf,
                                               output_type="ndarray")
    point, node = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)
    dx = px[node] - centres_x[point]
    dy = py[node] - centres_y[point]

    def total(values):
        return np.bincount(point, weights=values, minlength=count)

    s0 = np.bincount(point, minlength=count).astype(np.float64)
    sx, sy = total(dx), total(dy)
    sxx, sxy, syy = total(dx * dx), total(dx * dy), total(dy * dy)
    matrix = np.empty((count, 3, 3))
    matrix[:, 0] = np.column_stack((s0, sx, sy))
    matrix[:, 1] = np.column_stack((sx, sxx, sxy))
    matrix[:, 2] = np.column_stack((sy, sxy, syy))
    rhs = np.empty((count, 3, 2))
    for column, values in enumerate((pu[node], pv[node])):
        rhs[:, 0, column] = total(values)
        rhs[:, 1, column] = total(values * dx)
        rhs[:, 2, column] = total(values * dy)
    point_flags = np.full(count, flag_codes.OK, dtype=np.int8)
    point_flags[s0 < min_nodes] = flag_codes.OUTSIDE
    # the same degeneracy test as the DIC strain plane fits (nodes on one line)
    determinant = np.linalg.det(matrix)
    scale = np.abs(s0 * sxx * syy) + 1e-300
    point_flags[(point_flags == flag_codes.OK)
                & (np.abs(determinant) <= 1e-9 * scale)] = flag_codes.NO_TEXTURE
    good = point_flags == flag_codes.OK
    parameters = np.full((count, 6), np.nan)
    if np.any(good):
        solution = np.linalg.solve(matrix[good], rhs[good])  # (n, 3, 2): a, b, c of u, v
        parameters[good] = np.column_stack((solution[:, 0, 0], solution[:, 1, 0],
                                            solution[:, 2, 0], solution[:, 0, 1],
                                            solution[:, 1, 1], solution[:, 2, 1]))
    return parameters, s0.astype(np.int64), point_flags


def surface_strain_map(initial_position: np.ndarray, displacement: np.ndarray,
                       spacing: float, *, subset: float | None = None,
                       pixel_size: float | None = None, window: int = 5,
                       measure: str = "small", face: str | None = None,
                       depth: float | None = None, min_nodes: int = 6,
                       index: int = 1) -> SurfaceStrainMap:
    """Displacement and strain maps of a lattice on a regular DIC-like grid.

    Parameters
    ----------
    initial_position : ndarray, shape (N, 2) or (N, 3)
        Initial node positions, m.
    displacement : ndarray, shape (N, 2) or (N, 3)
        Current node displacements (position - initial position), m.
    spacing : float
        Distance between grid points (the DIC step), m.
    subset : float, optional
        Side of the square subset over which node displacements are fitted, m; rounded
        to an odd number of pixels. Default ``3 * spacing``.
    pixel_size : float, optional
        Pixel of the virtual camera, m/px; ``spacing`` must be a whole number of pixels.
        Default ``spacing / 10`` (the DIC default step of 10 px).
    window : int
        Strain plane-fit window, odd, grid points (as ``mesolab dic --window``).
    measure : {"small", "green-lagrange"}
        Strain measure (:func:`mesolab.dic.strain.compute_strain`).
    face : str, optional
        3D only: the face mapped (:data:`FACES`, default "y-", the front face y = min).
    depth : float, optional
        3D only: thickness of the surface layer of nodes, m (:func:`face_nodes`).
    min_nodes : int
        Fewest nodes in a subset for a valid point (>= 3).
    index : int
        Image number of the record (``PairResult.index``).

    Returns
    -------
    SurfaceStrainMap
    """
    initial = np.asarray(initial_position, dtype=np.float64)
    moved = np.asarray(displacement, dtype=np.float64)
    if initial.ndim != 2 or initial.shape[1] not in (2, 3) or initial.shape[0] < 3:
        raise InputError(f"initial_position must have shape (N >= 3, 2 or 3) "
                         f"(got {initial.shape})")
    if moved.shape != initial.shape:
        raise InputError(f"displacement must have the shape of initial_position "
                         f"{initial.shape} (got {moved.shape})")
    if not (np.all(np.isfinite(initial)) and np.all(np.isfinite(moved))):
        raise InputError("initial_position and displacement must be finite")
    spacing = _positive("spacing", spacing)
    subset_m = SUBSET_PER_SPACING * spacing if subset is None else _positive("subset", subset)
    pixel = spacing / PIXELS_PER_SPACING if pixel_size is None else _positive(
        "pixel_size", pixel_size)
    step = int(round(spacing / pixel))
    if step < 1 or abs(step * pixel - spacing) > 1e-6 * spacing:
        raise InputError(f"spacing must be a whole number of pixels of {pixel!r} m "
                         f"(got {spacing!r} m = {spacing / pixel:.4g} px)")
    subset_px = 2 * int(round(0.5 * (subset_m / pixel - 1.0))) + 1
    if subset_px < 5:
        raise InputError(f"subset must be >= 5 pixels of {pixel!r} m (got {subset_m!r} m)")
    if measure not in MEASURES:
        raise InputError(f"measure must be one of {', '.join(MEASURES)} (got {measure!r})")
    if isinstance(min_nodes, bool) or not isinstance(min_nodes, (int, np.integer)) \
            or min_nodes < 3:
        raise InputError(f"min_nodes must be an integer >= 3 (got {min_nodes!r})")
    dimension = initial.shape[1]
    if dimension == 2:
        if face is not None:
            raise InputError(f"face applies to 3D specimens only (got {face!r} in 2D)")
        basis = np.eye(2)
        chosen = np.arange(initial.shape[0])
    else:
        face = DEFAULT_FACE if face is None else face
        chosen = face_nodes(initial, face, depth)
        basis = np.asarray(FACES[face])
    if chosen.size < 3:
        raise InputError(f"face {face!r} holds {chosen.size} node(s); need >= 3")
    plane = initial[chosen] @ basis.T  # (n, 2): right, up, m
    motion = moved[chosen] @ basis.T
    origin = np.array([plane[:, 0].min(), plane[:, 1].max()])
    extent = np.array([plane[:, 0].max() - origin[0], origin[1] - plane[:, 1].min()])
    width, height = (int(np.ceil(e / pixel - 1e-9)) for e in extent)
    if min(width, height) < subset_px:
        raise InputError(f"subset of {subset_px} px must fit the face of {width}x{height} px "
                         f"(pixel_size {pixel!r} m)")
    grid = make_grid((height, width), subset_px, step)
    # node coordinates and displacements in image px (y down, pixel i centred on i)
    px = (plane[:, 0] - origin[0]) / pixel - 0.5
    py = (origin[1] - plane[:, 1]) / pixel - 0.5
    pu = motion[:, 0] / pixel
    pv = -motion[:, 1] / pixel
    gx, gy = grid.points()
    parameters, nodes, point_flags = _affine_fit(px, py, pu, pv, gx.astype(np.float64),
                                                 gy.astype(np.float64), 0.5 * subset_px,
                                                 int(min_nodes))
    shape = grid.shape
    parameters = parameters.reshape(shape + (6,))
    point_flags = point_flags.reshape(shape)
    info = {"source": "lattice", "shape_function": "affine least squares over subset nodes",
            "pixel_size_m": pixel, "spacing_m": spacing, "subset_m": subset_px * pixel,
            "face": face, "depth_m": depth, "min_nodes": int(min_nodes),
            "face_nodes": int(chosen.size)}
    field_ = DisplacementField(
        grid=grid, u=parameters[..., 0].copy(), v=parameters[..., 3].copy(),
        parameters=parameters,
        quality=np.where(point_flags == flag_codes.OK, 1.0, 0.0),
        flags=point_flags, iterations=np.zeros(shape, dtype=np.int32), method="lattice",
        info=info)
    strain = compute_strain(field_.u, field_.v, step, subset_px, window, measure)
    result = PairResult(index=int(index), displacement=field_, strain=strain, seconds=0.0)
    return SurfaceStrainMap(result=result, pixel_size=pixel, origin=origin, basis=basis,
                            face=face, image_shape=(height, width),
                            nodes=nodes.reshape(shape), info=info)


def write_strain_map(stem: str | Path, surface: SurfaceStrainMap, maps: bool = False,
                     background: np.ndarray | None = None) -> list[str]:
    """Write ``stem.csv`` and ``stem.npz`` (and the PNG maps) with the DIC module's writers.

    The files are those of ``mesolab dic`` for one image (``dic_NNN.csv``: x, y, u, v
    in px, exx, eyy, exy, quality; ``dic_NNN.npz``: the (ny, nx) arrays with flags and
    affine parameters; ``dic_NNN_{u,v,exx,eyy,exy}.png``). Returns the file names.
    """
    from mesolab.dic.output import write_csv, write_maps, write_npz

    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    write_csv(stem.with_name(stem.name + ".csv"), surface.result)
    write_npz(stem.with_name(stem.name + ".npz"), surface.result)
    names = [stem.name + ".csv", stem.name + ".npz"]
    if maps:
        names += write_maps(stem, surface.result, background)
    return names


def strain_map_record(surface: SurfaceStrainMap, files: list[str], step: int | None = None
                      ) -> dict:
    """The per-image record of the DIC ``summary.json`` with the lattice settings added."""
    from mesolab.dic.output import image_record

    record = image_record(surface.result, "lattice", files)
    record.update(step=step, pixel_size_m=surface.pixel_size,
                  origin_m=[float(v) for v in surface.origin], face=surface.face,
                  image_px=list(surface.image_shape),
                  subset_px=int(surface.result.displacement.grid.subset),
                  step_px=int(surface.result.displacement.grid.step))
    return record


def append_record(path: str | Path, record: dict, settings: dict | None = None) -> None:
    """Add (or replace, by ``index``) one record in a DIC-style summary file."""
    from mesolab.dic.output import write_summary

    path = Path(path)
    summary = json.loads(path.read_text()) if path.exists() else {
        "mesolab_dic": 1, "source": "lattice", "settings": settings or {}, "images": []}
    summary["images"] = [r for r in summary["images"] if r.get("index") != record["index"]]
    summary["images"].append(record)
    summary["images"].sort(key=lambda r: r["index"])
    write_summary(path, summary)


def load_map(path: str | Path) -> dict[str, np.ndarray]:
    """Arrays of a ``.npz`` map written by ``mesolab dic`` or :func:`write_strain_map`."""
    with np.load(Path(path)) as data:
        return {name: data[name] for name in data.files}


def plot_side_by_side(left: str | Path | dict, right: str | Path | dict, out: str | Path,
                      field_name: str = "exx", labels: tuple[str, str] = ("lattice", "DIC"),
                      pixel_sizes: tuple[float | None, float | None] = (None, None)) -> Path:
    """Two ``.npz`` maps (simulated and measured, Fig. 5.31) side by side, one colour scale.

    Parameters
    ----------
    left, right : path or dict
        Maps in the DIC ``.npz`` format (or their :func:`load_map` dicts).
    out : path
        PNG file written.
    field_name : {"u", "v", "exx", "eyy", "exy"}
    labels : two titles.
    pixel_sizes : m/px of each map, to draw both in mm (None: px).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if field_name not in ("u", "v", "exx", "eyy", "exy"):
        raise InputError(f"field_name must be one of u, v, exx, eyy, exy (got {field_name!r})")
    maps = [m if isinstance(m, dict) else load_map(m) for m in (left, right)]
    values = [np.asarray(m[field_name], dtype=float) for m in maps]
    finite = np.concatenate([v[np.isfinite(v)] for v in values])
    low, high = (np.percentile(finite, [1, 99]) if finite.size else (-1.0, 1.0))
    if high <= low:
        low, high = low - 1e-12, high + 1e-12
    figure, axes = plt.subplots(1, 2, figsize=(10, 4.4), dpi=110)
    image = None
    for ax, data, value, label, size in zip(axes, maps, values, labels, pixel_sizes,
                                            strict=True):
        xs, ys = np.asarray(data["x"], float), np.asarray(data["y"], float)
        scale, unit = (1.0, "px") if size is None else (1e3 * size, "mm")
        step = (xs[1] - xs[0]) if xs.size > 1 else 1.0
        extent = ((xs[0] - step / 2) * scale, (xs[-1] + step / 2) * scale,
                  (ys[-1] + step / 2) * scale, (ys[0] - step / 2) * scale)
        image = ax.imshow(np.ma.masked_invalid(value), extent=extent, cmap="jet", vmin=low,
                          vmax=high, interpolation="nearest")
        ax.set_title(f"{label}: {field_name}", fontsize=9)
        ax.set_xlabel(f"x ({unit})")
        ax.set_ylabel(f"y ({unit}, down)")
    figure.colorbar(image, ax=list(axes), label=f"{field_name} (-)" if field_name[0] == "e"
                    else f"{field_name} (px)")
    out = Path(out)
    figure.savefig(out)
    plt.close(figure)
    return out


def speckle_images(surface: SurfaceStrainMap, initial_position: np.ndarray,
                   displacement: np.ndarray, speckle: float = 4.0, seed: int = 0,
                   magnify: float = 1.0, supersample: int = 2
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Reference and deformed speckle images of the mapped face, for running the DIC on a
    simulated specimen (what a camera would see; :mod:`mesolab.dic.synthetic`).

    The deformed image is the speckle advected by the node displacements (times
    ``magnify``), linearly interpolated between nodes (Delaunay), zero outside them.

    Returns
    -------
    (reference, deformed) : two (H, W) float64 grey images of ``surface.image_shape``.
    """
    from scipy.interpolate import LinearNDInterpolator

    from mesolab.dic import synthetic

    initial = np.asarray(initial_position, dtype=np.float64)
    moved = np.asarray(displacement, dtype=np.float64)
    chosen = (np.arange(initial.shape[0]) if initial.shape[1] == 2
              else face_nodes(initial, surface.face, surface.info.get("depth_m")))
    plane = initial[chosen] @ surface.basis.T
    motion = moved[chosen] @ surface.basis.T * float(magnify)
    pixel = surface.pixel_size
    points = np.column_stack(((plane[:, 0] - surface.origin[0]) / pixel - 0.5,
                              (surface.origin[1] - plane[:, 1]) / pixel - 0.5))
    values = np.column_stack((motion[:, 0] / pixel, -motion[:, 1] / pixel))
    interpolate = LinearNDInterpolator(points, values, fill_value=0.0)

    def field_px(x, y):
        uv = interpolate(x.ravel(), y.ravel())
        return uv[:, 0].reshape(x.shape), uv[:, 1].reshape(x.shape)

    pattern = synthetic.SpecklePattern(surface.image_shape, size=speckle, seed=seed)
    reference = synthetic.render(pattern, surface.image_shape, supersample=supersample)
    deformed = synthetic.render(pattern, surface.image_shape, field_px,
                                supersample=supersample)
    return reference, deformed
