import numpy as np
import pytest

from mesolab.analysis.process_zone import integrated_opening, process_zone_width
from mesolab.errors import InputError


def test_gaussian_band_full_width_at_half_maximum():
    spacing = 0.0005
    x = np.arange(200) * spacing
    sigma = 0.0025
    centre = np.linspace(0.04, 0.06, 30)[:, None]     # a slightly inclined crack
    strain = 0.004 * np.exp(-0.5 * ((x[None, :] - centre) / sigma) ** 2) + 1e-5
    zone = process_zone_width(strain, spacing, threshold=0.5)
    fwhm = 2 * np.sqrt(2 * np.log(2)) * sigma
    # The 1e-5 background shifts the half level slightly; interpolation error ~1 %.
    assert zone.width == pytest.approx(fwhm, rel=0.02)
    np.testing.assert_allclose(zone.centres, centre.ravel(), atol=spacing)
    # Eq. 3.7 over the zone: the Gaussian's integral inside +-FWHM/2 is 76 % of the total.
    assert np.median(zone.opening) == pytest.approx(0.761 * 0.004 * sigma * np.sqrt(2 * np.pi),
                                                    rel=0.05)


def test_box_band_and_axis():
    strain = np.zeros((5, 40))
    strain[:, 10:17] = 0.002                      # 7 points above threshold
    zone = process_zone_width(strain, 0.001, threshold=0.5)
    # Crossings interpolate half way to the zero neighbours: 7 - 1 + 2 * 0.5 = 7 points.
    np.testing.assert_allclose(zone.widths, 0.007)
    assert process_zone_width(strain.T, 0.001, crack_axis=1).width == pytest.approx(0.007)
    np.testing.assert_allclose(integrated_opening(strain, 0.001), 7 * 0.002 * 0.001)


def test_lines_without_peak_are_nan_and_bad_input():
    strain = np.zeros((3, 10))
    strain[1, 4] = 1.0
    zone = process_zone_width(strain, 0.001)
    assert np.isnan(zone.widths[0]) and np.isfinite(zone.widths[1])
    with pytest.raises(InputError, match="threshold"):
        process_zone_width(strain, 0.001, threshold=1.5)
    with pytest.raises(InputError, match="spacing"):
        process_zone_width(strain, 0.0)
