"""Precision studies of mesolab.dic (Figs. 3.7-3.9), at a small size.

Run with ``.venv/bin/python -m pytest tests/validation/test_dic_precision.py -m validation -s``.
"""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.dic.precision import precision_study, translation_study

pytestmark = pytest.mark.validation


def test_translation_study_writes_bias_and_noise(tmp_path):
    rows = translation_study(tmp_path, shifts=np.arange(0.0, 1.0001, 0.125))
    assert (tmp_path / "translation.csv").exists() and (tmp_path / "translation.png").exists()
    for method in ("icgn", "thesis-pearson-sinc256", "thesis-pearson-spline36"):
        mine = [r for r in rows if r["method"] == method]
        bias = max(abs(r["bias_u"]) for r in mine)
        noise = max(r["noise_u"] for r in mine)
        print(f"\n{method}: max |bias| {bias:.4f} px, max noise {noise:.4f} px")
        if method == "icgn":
            assert bias < 0.005 and noise < 0.01
        else:
            assert bias < 0.02 and noise < 0.02


def test_precision_study_zero_strain_channels(tmp_path):
    rows = precision_study(tmp_path, subsets=(21, 41, 61), criteria=("pearson", "r1"),
                           interpolations=("sinc256", "spline36"),
                           channels=("luminance", "red", "mean"), shape=(160, 400), noise=4.0)
    assert (tmp_path / "precision_zero.csv").exists() and (tmp_path / "precision_zero.png").exists()
    for r in rows:
        print(r["channel"], r["criterion"], r["interpolation"], r["subset"], f"{r['std_exx']:.5f}")
    best = [r["std_exx"] for r in rows if r["channel"] == "luminance"
            and r["criterion"] == "pearson" and r["interpolation"] == "sinc256"]
    assert best[0] > best[-1]  # Fig. 3.8: precision improves with the subset size
    by_channel = {c: np.mean([r["std_exx"] for r in rows if r["channel"] == c])
                  for c in ("luminance", "red", "mean")}
    # Fig. 3.7 e, f: Y is better than R alone for yellow/black speckle with sensor noise.
    assert by_channel["luminance"] < by_channel["red"]


def test_precision_study_stripes(tmp_path):
    rows = precision_study(tmp_path, subsets=(31, 101, 201), criteria=("pearson",),
                           interpolations=("sinc256",), case="stripes", shape=(260, 900),
                           noise=1.0)
    assert (tmp_path / "precision_stripes.png").exists()
    stds = [r["std_exx"] for r in rows]
    print("stripes std(exx - exact) for subsets 31, 101, 201:", [f"{s:.5f}" for s in stds])
    # Figs. 3.11-3.12: a very large subset blurs the 0 / 0.0033 steps.
    assert stds[-1] > stds[1]
