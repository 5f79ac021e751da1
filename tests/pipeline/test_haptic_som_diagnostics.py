"""SOM-stage diagnostics of the haptic chain (issue 12) on hand-made vectors and a small map."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.models.som import SOM
from devrobot.pipeline.haptic_som_diagnostics import format_line, input_geometry, som_diagnostics


def test_input_geometry_by_hand():
    # two labels on the unit circle: a at 0 and 10 deg, b at 80 and 90 deg
    deg = np.radians([0.0, 10.0, 80.0, 90.0])
    X = np.column_stack([np.cos(deg), np.sin(deg)])
    labels = np.array(["a", "a", "b", "b"])
    g = input_geometry(X, labels)
    assert g["cosine_within"] == pytest.approx(np.cos(np.radians(10)))
    between = np.mean(np.cos(np.radians([80, 90, 70, 80])))
    assert g["cosine_between"] == pytest.approx(between)
    # nearest other / nearest same: the chords of 70 and 10 deg for the inner two, 80 / 10 out
    chord = lambda a: 2 * np.sin(np.radians(a) / 2)  # noqa: E731
    assert g["margin_min"] == pytest.approx(chord(70) / chord(10))
    assert g["thin_margins"] == 0 and g["stm_loo"] == 1.0
    # centring: the mean direction (45 deg) removed, the labels point opposite ways
    assert g["centred_cosine_between"] < -0.9 < 0.9 < g["centred_cosine_within"]
    assert g["pc1_variance"] > 0.9  # the four points lie close to one line (the chord)


def test_a_common_component_hides_in_raw_cosines_but_not_in_the_margin():
    rng = np.random.default_rng(0)
    centres = rng.standard_normal((3, 20))
    X = np.repeat(centres, 4, axis=0) + 0.05 * rng.standard_normal((12, 20))
    labels = np.repeat(["p", "q", "r"], 4)
    common = X + 50.0 * np.ones(20)  # a large shared component
    raw, shifted = input_geometry(X, labels), input_geometry(common, labels)
    assert shifted["cosine_between"] > 0.99  # every pair looks alike by cosine
    assert shifted["centred_cosine_between"] == pytest.approx(raw["centred_cosine_between"])
    assert shifted["margin_min"] == pytest.approx(raw["margin_min"])  # distances unchanged
    assert raw["margin_min"] > 3 and raw["pca2_loo"] == 1.0
    with pytest.raises(ValueError, match="expected"):
        input_geometry(X[:2], labels[:2])


def test_som_diagnostics_counts_units_and_errors():
    rng = np.random.default_rng(1)
    X = np.vstack([rng.normal(0, 0.01, (5, 3)), rng.normal(1, 0.01, (5, 3))])
    labels = np.repeat(["near", "far"], 5)
    som = SOM(grid=(4, 4), epochs=20, sigma_start=2.0, random_state=0).fit(X)
    d = som_diagnostics(som, X, labels)
    assert set(d["units_per_object"]) == {"near", "far"}
    assert 2 <= d["distinct_units"] <= 10 and sum(d["units_per_object"].values()) >= 2
    assert d["quantization_error"] == pytest.approx(som.quantization_error(X))
    assert d["som_loo"] == 1.0 and len(d["qe_last_epochs"]) == 2
    line = format_line("m", {**input_geometry(X, labels), **d})
    assert line.startswith("m: cosine within") and "on-map LOO 1.00" in line
