"""Specimen boxes and notches of the bending and Nooru-Mohamed tests (Sect. 5.1, 5.7).

For ``loading.test = "three_point_bending"`` and ``"nooru_mohamed"`` the box and its
notches follow from the ``[loading]`` keys, so a scenario states the test's own
dimensions (D, span, thickness) and the box mesher and the :class:`Notch` cut do the rest.

Three-point bending (Fig. 3.13; Le Bellego et al. geometry): beam of depth D, span
``span`` (default 3 D) between the supports, ``overhang`` beyond each support (default
D/4, so the length is 3.5 D), notch ``notch_depth`` (D/10) deep and ``notch_width``
(3 mm) wide at mid-span on the bottom face. 3D: the third side is ``thickness``.

Nooru-Mohamed (Fig. 5.9): a ``depth`` x ``depth`` square (200 mm) with two notches
``notch_depth`` (25 mm) deep and ``notch_width`` (5 mm, assumed: the thesis does not
give it) wide at mid-height on the left and right faces; 3D: ``thickness`` (50 mm) thick.
"""

from __future__ import annotations

from mesolab.errors import InputError
from mesolab.specimen.build import Notch, SpecimenConfig

BENDING_SPAN_RATIO = 3.0
BENDING_OVERHANG_RATIO = 0.25
BENDING_NOTCH_RATIO = 0.1
BENDING_NOTCH_WIDTH = 0.003
NM_SIDE = 0.2
NM_THICKNESS = 0.05
NM_NOTCH_DEPTH = 0.025
NM_NOTCH_WIDTH = 0.005
BENDING_THICKNESS = 0.04


def bending_dimensions(loading) -> dict:
    """Resolved D, span, overhang, length, thickness, notch depth and width, m."""
    if loading.depth is None:
        raise InputError("loading.depth is required for three_point_bending (beam depth D "
                         "in m, e.g. 0.08)")
    depth = loading.depth
    span = loading.span if loading.span is not None else BENDING_SPAN_RATIO * depth
    overhang = (loading.overhang if loading.overhang is not None
                else BENDING_OVERHANG_RATIO * depth)
    return {"depth": depth, "span": span, "overhang": overhang,
            "length": span + 2 * overhang,
            "thickness": loading.thickness or BENDING_THICKNESS,
            "notch_depth": loading.notch_depth or BENDING_NOTCH_RATIO * depth,
            "notch_width": loading.notch_width or BENDING_NOTCH_WIDTH}


def nooru_mohamed_dimensions(loading) -> dict:
    """Resolved side, thickness, notch depth and width of the Nooru-Mohamed prism, m."""
    return {"side": loading.depth or NM_SIDE,
            "thickness": loading.thickness or NM_THICKNESS,
            "notch_depth": loading.notch_depth or NM_NOTCH_DEPTH,
            "notch_width": loading.notch_width or NM_NOTCH_WIDTH}


def derive_specimen(specimen: SpecimenConfig, loading) -> SpecimenConfig:
    """The specimen table with the box and notches of a bending or NM test filled in.

    Other tests return ``specimen`` unchanged. A ``specimen.size`` given explicitly must
    agree with the test's dimensions; explicit ``specimen.notches`` replace the default.
    """
    test = loading.test
    if test not in ("three_point_bending", "nooru_mohamed"):
        # their keys in other tests: mesolab.lattice.scenario.check_applicable
        return specimen
    dimension = specimen.dimension
    if test == "three_point_bending":
        dims = bending_dimensions(loading)
        size = [dims["length"], dims["depth"]]
        notches = [Notch(x=dims["length"] / 2, y=0.0, z=0.0 if dimension == 3 else None,
                         width=dims["notch_width"], depth=dims["notch_depth"],
                         width_axis="x")]
    else:
        if loading.path is None and loading.shear_force is None:
            raise InputError("loading.path must be '4a', '4b' or '4c' (or give "
                             "loading.shear_force in N) for nooru_mohamed (got None)")
        dims = nooru_mohamed_dimensions(loading)
        side = dims["side"]
        if dims["notch_depth"] >= side / 2:
            raise InputError(f"loading.notch_depth must be < half the side {side / 2} m "
                             f"(got {dims['notch_depth']})")
        size = [side, side]
        notches = [Notch(x=x, y=side / 2, z=0.0 if dimension == 3 else None,
                         width=dims["notch_width"], depth=dims["notch_depth"],
                         width_axis="y") for x in (0.0, side)]
    if dimension == 3:
        size.append(dims["thickness"])
    if "size" in specimen.model_fields_set:
        if any(abs(a - b) > 1e-9 * max(size) for a, b in zip(specimen.size, size,
                                                              strict=False)) \
                or len(specimen.size) != len(size):
            raise InputError(f"specimen.size must be {size} m for this {test} test, or "
                             f"be left out (got {specimen.size})")
    values = specimen.model_dump(exclude={"size", "notches"})
    values["size"] = size
    values["notches"] = ([n.model_dump() for n in specimen.notches]
                         if "notches" in specimen.model_fields_set else
                         [n.model_dump() for n in notches])
    try:
        return SpecimenConfig.model_validate(values)
    except Exception as error:  # pydantic: one line naming the key
        raise InputError(f"specimen for {test}: {error}".splitlines()[0]) from None
