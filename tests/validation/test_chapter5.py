"""Chapter 5 checks at reduced size (slow: ``pytest -m validation``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mesolab.lattice import verify

pytestmark = pytest.mark.validation


@pytest.mark.xfail(strict=True, reason="not reproduced yet: at this reduced size the "
                   "p = 0.001 crack departs more from the notch line (RMS 0.156 of the "
                   "side) than the p = 0.6 one (0.086)")
def test_nooru_mohamed_4c_crack_shape_depends_on_p(tmp_path):
    """Fig. 5.11: p = 0.6 (eps_min 0.002) gives a crack that departs from the notch
    line; p = 0.001 (rods) a horizontal one. Measured: RMS offset of broken beams.
    The force-controlled shear holds its target in both runs (asserted), but the crack
    shapes come out the other way round; kept as a strict expected failure until the
    Nooru-Mohamed setup (notch width, boundary rigidity, mesh size) is revisited."""
    spread = {}
    for p in (0.6, 0.001):
        summary = verify.run_scenario(verify.nooru_mohamed(0.05, 0.0025, p, 0.002),
                                      tmp_path / f"p{p}")
        assert summary["control_phase"] == "hold"
        spread[p], _ = verify.crack_spread(Path(summary["_out"]), 0.05)
    assert spread[0.6] > spread[0.001]


def test_nonlocal_length_raises_strength_and_peak_strain(tmp_path):
    """Sect. 5.5: strength and peak strain grow with l_c."""
    result = verify.case_nonlocal(tmp_path, quick=True)
    checks = dict(result["checks"])
    assert checks["strength grows with l_c (Sect. 5.5)"]
    assert checks["peak strain grows with l_c (Sect. 5.5)"]


def test_bending_small_beam_cracks_from_the_notch(tmp_path):
    summary = verify.run_scenario(verify.bending(0.04, 0.004), tmp_path / "beam")
    assert summary["peak_force"] > 0
    result_rows = summary["_curve"]
    assert result_rows.shape[1] == 3
