"""Digital image correlation (Kozicki 2007, Ch. 3) and a modern IC-GN method.

Two local subset methods share one grid, one set of per-point flags and one strain
computation:

* ``method="thesis"`` (:func:`correlate_thesis`): integer search with Pearson R2
  (Eq. 3.3) or R1 (Eq. 3.2), then spline36 (Eq. 3.4) or sinc256 (Eq. 3.5) interpolation
  of the correlation plane to 1/500 px (Sect. 3.2);
* ``method="icgn"`` (:func:`correlate_icgn`): inverse-compositional Gauss–Newton on
  ZNSSD, affine subsets, bicubic B-spline interpolation, seeded by FFT/integer search
  and reliability-guided repair.

Strain by local plane fits (:func:`compute_strain`), Eq. 3.7 zone width
(:func:`localized_zone_width`), synthetic images (:mod:`mesolab.dic.synthetic`), the
precision study of Figs. 3.7-3.9 (:mod:`mesolab.dic.precision`) and the ``mesolab dic``
command (:mod:`mesolab.dic.cli`).
"""

from mesolab.dic.analysis import PairResult, Settings, analyse_pair, analyse_sequence
from mesolab.dic.correlate import correlate_thesis, global_shift
from mesolab.dic.grid import DisplacementField, Grid, make_grid
from mesolab.dic.icgn import PreparedReference, correlate_icgn
from mesolab.dic.images import read_image, to_channel, write_image
from mesolab.dic.strain import StrainField, compute_strain, gauge_size, localized_zone_width

__all__ = [
    "DisplacementField", "Grid", "PairResult", "PreparedReference", "Settings", "StrainField",
    "analyse_pair", "analyse_sequence", "compute_strain", "correlate_icgn", "correlate_thesis",
    "gauge_size", "global_shift", "localized_zone_width", "make_grid", "read_image",
    "to_channel", "write_image",
]
