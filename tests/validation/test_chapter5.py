"""Chapter 5 checks at reduced size (slow: ``pytest -m validation``)."""

from __future__ import annotations

import json

import pytest

from mesolab.lattice import verify_bending, verify_cases, verify_nooru_mohamed, verify_runs

pytestmark = pytest.mark.validation


def test_nooru_mohamed_4c_crack_shape_depends_on_p(tmp_path):
    """Fig. 5.11: p = 0.6 (eps_min 0.002) gives cracks that leave the notch line in the
    sense the shear opens them; p = 0.001 (rods) cracks along it. Measured on a 100 mm
    prism at g = 2.5 mm: the inclination of the macro-cracks from the notch tips
    (cracks.crack_spread), the shear held at 0.6 of each lattice's own F_s,max (the
    peak of a shear-only run at F_T = 0; 4c holds F_s,max; the thesis's 27.38 kN scaled
    by size was 0.1-0.2 of the model's capacity and gave cracks along the notch line
    for both p)."""
    result = verify_nooru_mohamed.case_nooru_mohamed(tmp_path, quick=True)
    for p in (0.6, 0.001):
        summary = json.loads((tmp_path / f"p{p}" / "summary.json").read_text())
        assert summary["control_phase"] == "hold"
        assert summary["shear_force_held_mean"] == pytest.approx(
            summary["shear_force_target"], rel=0.05)
    assert dict(result["checks"])[
        "p = 0.6 cracks incline more from the notch line than p = 0.001 (Fig. 5.11)"]


def test_nonlocal_length_raises_strength_and_peak_strain(tmp_path):
    """Sect. 5.5: strength and peak strain grow with l_c."""
    result = verify_cases.case_nonlocal(tmp_path, quick=True)
    checks = dict(result["checks"])
    assert checks["strength grows with l_c (Sect. 5.5)"]
    assert checks["peak strain grows with l_c (Sect. 5.5)"]


def test_bending_small_beam_cracks_from_the_notch(tmp_path):
    summary = verify_runs.run_scenario(verify_bending.bending(0.04, 0.004), tmp_path / "beam")
    assert summary["peak_force"] > 0
    result_rows = summary["_curve"]
    assert result_rows.shape[1] == 4  # step, deflection, force, cmod
    # the notch mouth opens as the beam is bent: CMOD grows with the deflection
    elastic = result_rows[1: max(3, len(result_rows) // 4)]
    assert (elastic[:, 3] > 0).all()
    assert summary["cmod_at_peak"] > elastic[-1, 3]


def test_compression_poisson_ratio_rises_from_0_2_after_the_elastic_regime(tmp_path):
    """Sect. 5.6, Figs. 5.26-5.27, quick size (5 cm, g = 2 mm, 40 %, about 75 s):
    Poisson's ratio from about 0.2, below 0.4 up to the first removal, then more than
    doubling; the stress-strain slope falls after it. Measured: 0.18, 0.20, 0.60; 21.1
    -> 13.4 GPa."""
    result = verify_cases.case_compression(tmp_path, quick=True)
    for label, ok in result["checks"]:
        assert ok, label


def test_mesh_randomness_and_type_set_the_brittleness(tmp_path):
    """Sect. 4.9.3 (Table 4.7, Figs. 4.31-4.32), g = 5 mm, lattices 1-3, about 20 s: the
    regular Delaunay mesh (a) is more brittle than the irregular one (c, s = 1.2 g), and
    Delaunay (b) more brittle than the non-Delaunay mesh (e), by Sect. 5.1's post- over
    pre-peak energy. Measured (docs/verification.md): a < c on 10 of 10 lattices, b < e
    on 9 of 10; here the lattices' medians."""
    import numpy as np

    from mesolab.analysis.curves import energy_ductility
    from mesolab.lattice.verify_mesh import mesh_scenario

    def median(name: str, seeds) -> float:
        return float(np.median([energy_ductility(verify_runs.run_scenario(
            mesh_scenario(name, seed), tmp_path / name / str(seed))) for seed in seeds]))

    assert median("a", (1,)) < median("c", (1, 2, 3))
    assert median("b", (1, 2, 3)) < median("e", (1, 2, 3))


def test_eps_max_crushes_p_0_6_in_a_horizontal_band_and_leaves_p_0_001_alone(tmp_path):
    """Sect. 5.1, Figs. 5.3-5.4 (Table 5.1 g and l), a 5 cm square at g = 2 mm, lattice
    1, about 30 s: with eps_max = 0.002 the p = 0.6 square collapses before its global
    strain reaches eps_max, the beams crushed in compression lying in one horizontal
    band ("the main crack is horizontal"), and the strength rises with p; at p = 0.001
    no beam is crushed, tension failures come first. Measured (docs/verification.md):
    crushed band 5-11 deg from the horizontal at 5 cm, 28.9 against 6.7 MPa."""
    from mesolab.lattice import verify_compression_one_phase as case

    def run(p: float) -> dict:
        data = case.compression_scenario(0.05, 0.002, p, 1, "smooth", case.EPS_MAX,
                                         case.CRUSHING_MAX_STRAIN)
        return verify_runs.run_scenario(data, tmp_path / f"p{p}")

    stiff, soft = run(0.6), run(0.001)
    assert abs(stiff["strain_at_peak"]) < case.EPS_MAX
    assert case.crushed_share(stiff) > 0.0
    assert case.crushed_axis(stiff) < case.HORIZONTAL_TOLERANCE
    assert case.crushed_share(soft) == 0.0
    assert abs(stiff["peak_stress"]) > 2.0 * abs(soft["peak_stress"])
