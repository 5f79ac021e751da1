"""Model figures (`devrobot.viz.model_plots`) and model renders (`devrobot.viz.model_renders`).

Small models fitted on tiny data; every figure is written with `save_figure` and read back as a
PNG, and its content is checked against the arrays it was drawn from (panel counts, the values
behind colours, the motor slots a SOM neuron writes). The render tests need pybullet.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgba

from devrobot.data.synthetic_touch import synthetic_touches
from devrobot.icub import ARM_MOTORS, ICUBSIM_ARM_LIMITS, THESIS_NORMALIZATION_RANGES
from devrobot.models.mrf_som import MRFSOM
from devrobot.models.som import SOM
from devrobot.viz import model_plots as mp
from devrobot.viz import model_renders as mr
from devrobot.viz import save_figure
from devrobot.viz.skin_map import part_map

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
HISTORY_KEYS = [
    f"{split}_{metric}_{direction}"
    for split in ("train", "validation")
    for metric in ("mse", "error")
    for direction in ("forward", "backward")
]


def assert_png(fig, path: Path) -> None:
    written = save_figure(fig, path)
    data = Path(written).read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 5_000, f"{path.name}: suspiciously small PNG ({len(data)} bytes)"


def unit_axes(fig) -> list:
    return [ax for ax in fig.axes if ax.get_label().startswith("unit ")]


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def som() -> SOM:
    data = np.random.default_rng(1).random((40, 5))
    return SOM(grid=(3, 4), epochs=3, random_state=0).fit(data)


@pytest.fixture(scope="module")
def mrf_forearm() -> MRFSOM:
    touches = synthetic_touches("forearm", sizes=(1, 2))
    return MRFSOM(grid=(4, 3), regions="quadrants", epochs=2, random_state=0).fit(touches)


@pytest.fixture(scope="module")
def mrf_hand() -> MRFSOM:
    touches = synthetic_touches("hand")
    return MRFSOM(grid=(3, 4), regions="fingers_palm", epochs=2, random_state=0).fit(touches)


@pytest.fixture
def history() -> dict[str, list[float]]:
    rng = np.random.default_rng(2)
    return {key: list(rng.random(12)) for key in HISTORY_KEYS}


# ---------------------------------------------------------------------- SOM component planes
@pytest.mark.parametrize("topology", ["rectangular", "hexagonal"])
def test_som_weight_planes_one_panel_per_feature_and_umatrix(tmp_path, topology):
    data = np.random.default_rng(1).random((40, 3))
    fitted = SOM(grid=(3, 4), topology=topology, epochs=3, random_state=0).fit(data)
    names = ["shoulder pitch", "shoulder roll", "elbow"]
    fig = mp.plot_som_weight_planes(fitted, names)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == [*names, "U-matrix"]
    for k, ax in enumerate(panels):
        (cells,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
        expected = fitted.umatrix().ravel() if k == len(names) else fitted.weights_[:, k]
        np.testing.assert_allclose(cells.get_array(), expected)
        assert len(cells.get_paths()) == 12
    assert_png(fig, tmp_path / f"planes_{topology}.png")


def test_som_weight_planes_rejects_wrong_names(som):
    with pytest.raises(ValueError, match="feature names"):
        mp.plot_som_weight_planes(som, ["a", "b"])


# ---------------------------------------------------------------------- MRF-SOM touch maps
@pytest.mark.parametrize(
    ("fixture", "part"), [("mrf_forearm", "left_forearm"), ("mrf_hand", "right_hand")]
)
def test_mrf_touch_maps_one_cell_per_neuron(request, tmp_path, fixture, part):
    mrf = request.getfixturevalue(fixture)
    rows, cols = mrf.grid
    fig = mp.plot_mrf_som_touch_maps(mrf, part)
    cells = unit_axes(fig)
    assert len(cells) == rows * cols
    shapes = part_map(part)
    n_polygons = sum(len(shape.polygons) for shape in shapes)
    owner = [shape.chip for shape in shapes for _ in shape.polygons]
    for ax in cells:
        unit = int(ax.get_label().split()[1])
        (chips,) = ax.collections
        faces = chips.get_facecolors()
        assert len(faces) == n_polygons
        outside = ~mrf.masks_[unit][owner]
        np.testing.assert_allclose(faces[outside], [to_rgba(mp._OUTSIDE_MASK)] * outside.sum())
        # the strongest chip of the neuron is drawn brightest among its chips
        strongest = int(np.argmax(mrf.weights_[unit]))
        luminance = faces[:, :3] @ [0.299, 0.587, 0.114]
        assert luminance[owner.index(strongest)] == pytest.approx(luminance[~outside].max())
    # border colour follows the mask region; each region has a legend entry
    border = {
        int(ax.get_label().split()[1]): to_rgba(ax.spines["top"].get_edgecolor()) for ax in cells
    }
    for r in range(len(mrf.region_names_)):
        colours = {border[u] for u in np.flatnonzero(mrf.neuron_region_ == r)}
        assert len(colours) == 1
    assert len(set(border.values())) == len(mrf.region_names_)
    legend_text = [t.get_text() for t in fig.legends[0].get_texts()]
    for name in mrf.region_names_:
        assert name.replace("_", " ") in legend_text
    assert_png(fig, tmp_path / f"mrf_{part}.png")


def test_mrf_touch_maps_at_thesis_size(tmp_path):
    touches = synthetic_touches("forearm", sizes=(1,))
    mrf = MRFSOM(regions="quadrants", epochs=1, random_state=0).fit(touches)  # 12 x 9
    fig = mp.plot_mrf_som_touch_maps(mrf, "right_forearm", per_neuron=True)
    assert len(unit_axes(fig)) == 108
    assert_png(fig, tmp_path / "mrf_thesis.png")


def test_mrf_touch_maps_rejects_other_part(mrf_forearm):
    with pytest.raises(ValueError, match="9 chips"):
        mp.plot_mrf_som_touch_maps(mrf_forearm, "left_hand")


# ---------------------------------------------------------------------- BAL
def test_bal_training_curves_scales_errors_and_marks_early_stop(tmp_path, history):
    fig = mp.plot_bal_training_curves(history, planned_epochs=40)
    ax_mse, ax_err = fig.axes
    for ax, metric in ((ax_mse, "mse"), (ax_err, "error")):
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert {"train forward", "train backward", "test forward", "test backward"} <= set(lines)
        np.testing.assert_allclose(
            lines["test backward"].get_ydata(),
            100.0 ** (metric == "error") * np.asarray(history[f"validation_{metric}_backward"]),
        )
        np.testing.assert_array_equal(lines["train forward"].get_xdata(), np.arange(1, 13))
        stop = [line for label, line in lines.items() if label.startswith("early stop")]
        assert len(stop) == 1 and stop[0].get_xdata()[0] == 12
    assert_png(fig, tmp_path / "bal.png")


def test_bal_training_curves_without_early_stop_or_validation(history):
    train_only = {k: v for k, v in history.items() if k.startswith("train_")}
    fig = mp.plot_bal_training_curves(train_only, planned_epochs=12)
    labels = [line.get_label() for ax in fig.axes for line in ax.get_lines()]
    assert not any(label.startswith("early stop") for label in labels)
    assert not any(label.startswith("test") for label in labels)
    with pytest.raises(ValueError, match="no per-epoch"):
        mp.plot_bal_training_curves({})


def test_hidden_heatmap_draws_the_same_random_samples(tmp_path):
    rng = np.random.default_rng(3)
    forward, backward = rng.random((90, 20)), rng.random((90, 20))
    fig = mp.plot_hidden_heatmap(forward, backward, n_samples=70, random_state=5)
    images = [image for ax in fig.axes for image in ax.images]
    assert len(images) == 2
    shown_forward, shown_backward = (np.asarray(image.get_array()) for image in images)
    assert shown_forward.shape == shown_backward.shape == (70, 20)
    rows = [int(np.flatnonzero((forward == row).all(axis=1))[0]) for row in shown_forward]
    np.testing.assert_array_equal(shown_backward, backward[rows])
    assert all(image.get_clim() == (0.0, 1.0) for image in images)
    assert_png(fig, tmp_path / "heat.png")
    small = mp.plot_hidden_heatmap(forward[:10], backward[:10], n_samples=70)
    assert small.axes[0].images[0].get_array().shape == (10, 20)
    with pytest.raises(ValueError, match="same n_hidden"):
        mp.plot_hidden_heatmap(forward, backward[:, :5])


def test_hidden_variation_sorted_by_range(tmp_path):
    rng = np.random.default_rng(4)
    forward = rng.random((50, 30)) * rng.random(30)
    backward = 0.5 + 0.1 * rng.standard_normal((50, 30))
    fig = mp.plot_hidden_variation(forward, backward)
    panels = [ax for ax in fig.axes if ax.collections]
    assert len(panels) == 2
    for ax, block in zip(panels, (forward, backward)):
        (ranges,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        segments = ranges.get_segments()
        assert len(segments) == 30
        spans = np.array([seg[1, 1] - seg[0, 1] for seg in segments])
        assert np.all(np.diff(spans) >= -1e-12)
        np.testing.assert_allclose(np.sort(spans), np.sort(np.ptp(block, axis=0)))
        (means,) = [line for line in ax.get_lines() if line.get_label() == "mean"]
        order = np.argsort(np.ptp(block, axis=0), kind="stable")
        np.testing.assert_allclose(means.get_ydata(), block.mean(axis=0)[order])
    assert_png(fig, tmp_path / "variation.png")


# ---------------------------------------------------------------------- complete model
def test_complete_model_counts_table_and_bars(tmp_path):
    table = [
        {"label": "notouch", "success": 1.0, "success_std": None,
         "correct": 60, "ghost": 0, "missed": 0, "other": 0},
        {"label": "T0-dumped", "success": 0.8, "success_std": 0.02,
         "correct": 4261.5, "ghost": 823, "missed": 84, "other": 133},
    ]  # fmt: skip
    fig = mp.plot_complete_model_counts(table)
    ax_table, ax_bars = fig.axes
    (drawn,) = ax_table.tables
    cells = drawn.get_celld()
    assert cells[0, 0].get_text().get_text() == "Data set"
    assert cells[2, 1].get_text().get_text() == "80.0 ± 2.0 %"
    assert cells[2, 2].get_text().get_text() == "4,261.5"
    assert cells[1, 1].get_text().get_text() == "100.0 %"
    bars = ax_bars.patches
    assert len(bars) == 4 * len(table)
    widths = np.array([bar.get_width() for bar in bars]).reshape(4, len(table))
    np.testing.assert_allclose(widths.sum(axis=0), 100.0)
    np.testing.assert_allclose(widths[1, 1], 100 * 823 / (4261.5 + 823 + 84 + 133))
    assert_png(fig, tmp_path / "counts.png")
    with pytest.raises(ValueError, match="lacks"):
        mp.plot_complete_model_counts([{"label": "x", "success": 1.0}])


def test_confusion_matrix_counts_and_row_percentages(tmp_path):
    matrix = np.array([[90, 10], [5, 45]])
    fig = mp.plot_confusion_matrix(matrix, ["no touch", "touch"], title="Touch filter")
    (ax,) = [a for a in fig.axes if a.images]
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == sorted(["90\n90.0 %", "10\n10.0 %", "5\n10.0 %", "45\n90.0 %"])
    np.testing.assert_allclose(ax.images[0].get_array(), [[90, 10], [10, 90]])
    assert [t.get_text() for t in ax.get_yticklabels()] == ["no touch", "touch"]
    assert_png(fig, tmp_path / "confusion.png")
    empty_row = mp.plot_confusion_matrix(np.array([[0, 0], [1, 3]]), ["a", "b"])
    assert "0\nn/a" in [t.get_text() for t in empty_row.axes[0].texts]
    with pytest.raises(ValueError, match="square"):
        mp.plot_confusion_matrix(np.ones((2, 3)), ["a", "b"])


# ---------------------------------------------------------------------- neuron motors
@pytest.mark.parametrize(
    ("chain", "first", "n_joints", "arm_joints"),
    [
        ("left_forearm", 3, 5, range(0, 5)),
        ("left_hand", 8, 11, range(5, 16)),
        ("right_forearm", 19, 5, range(0, 5)),
        ("right_hand", 24, 11, range(5, 16)),
    ],
)
def test_som_neuron_motors_writes_only_the_chain_slots(chain, first, n_joints, arm_joints):
    rng = np.random.default_rng(5)
    weights = rng.random((6, n_joints))
    base = rng.uniform(-30, 30, 35)
    for ranges, table in (("thesis", THESIS_NORMALIZATION_RANGES), ("icubsim", ICUBSIM_ARM_LIMITS)):
        motors = mr.som_neuron_motors(weights, chain, base, ranges)
        assert motors.shape == (6, 35)
        slots = np.arange(first, first + n_joints)
        np.testing.assert_array_equal(mr.chain_motor_slots(chain), slots)
        lo, hi = table[list(arm_joints), 0], table[list(arm_joints), 1]
        np.testing.assert_allclose(motors[:, slots], lo + weights * (hi - lo))
        others = np.setdiff1d(np.arange(35), slots)
        np.testing.assert_array_equal(motors[:, others], np.tile(base[others], (6, 1)))
    names = mr.chain_motor_names(chain)
    assert names[0] == f"{chain.split('_')[0]}_{ARM_MOTORS[arm_joints[0]]}"
    assert len(names) == n_joints


def test_som_neuron_motors_rejects_bad_shapes():
    with pytest.raises(ValueError, match=r"\(n_units, 5\)"):
        mr.som_neuron_motors(np.zeros((4, 11)), "left_forearm", np.zeros(35))
    with pytest.raises(ValueError, match=r"\(35,\)"):
        mr.som_neuron_motors(np.zeros((4, 5)), "left_forearm", np.zeros(32))
    with pytest.raises(ValueError, match="unknown chain"):
        mr.som_neuron_motors(np.zeros((4, 5)), "left_arm", np.zeros(35))


def test_plots_and_neuron_motors_work_without_pybullet():
    script = textwrap.dedent(
        """
        import sys
        sys.modules["pybullet"] = None  # any import of it now fails
        import numpy as np
        from devrobot.viz import model_plots, model_renders
        motors = model_renders.som_neuron_motors(np.ones((2, 5)), "left_forearm", np.zeros(35))
        model_plots.plot_confusion_matrix(np.eye(2), ["no touch", "touch"])
        print(motors.shape)
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "(2, 35)"


# ---------------------------------------------------------------------- renders (pybullet)
@pytest.fixture(scope="module")
def session_config():
    pytest.importorskip("pybullet")
    from devrobot.config import SessionConfig

    return SessionConfig()


@pytest.mark.physics
def test_som_neuron_renders_on_the_map_grid(tmp_path, session_config, som):
    base = np.zeros(35)
    fig = mr.plot_som_neuron_renders(session_config, som, "left_forearm", base)
    cells = unit_axes(fig)
    assert len(cells) == 12 and all(len(ax.images) == 1 for ax in cells)
    first, last = (np.asarray(cells[k].images[0].get_array()) for k in (0, 11))
    assert first.shape == (mr.NEURON_RENDER_SIZE, mr.NEURON_RENDER_SIZE, 3)
    # units 0 and 11 sit in opposite map corners: their arm poses, hence images, differ
    assert not np.allclose(som.weights_[0], som.weights_[11])
    assert np.mean(np.any(first != last, axis=-1)) > 0.005
    assert_png(fig, tmp_path / "neurons.png")
    stepped = mr.plot_som_neuron_renders(session_config, som, "left_forearm", base, step=2)
    assert [ax.get_label() for ax in unit_axes(stepped)] == [f"unit {u}" for u in (0, 2, 8, 10)]
    capped = mr.plot_som_neuron_renders(session_config, som, "left_forearm", base, max_units=3)
    assert 1 <= len(unit_axes(capped)) <= 3


@pytest.mark.physics
def test_backward_predictions_two_rows(tmp_path, session_config, som):
    motors = mr.som_neuron_motors(som.weights_, "right_forearm", np.zeros(35))
    pairs = [(motors[0], motors[11]), (motors[3], motors[3])]
    fig = mr.plot_backward_predictions(session_config, pairs, titles=["a", "b"])
    images = [ax for ax in fig.axes if ax.images]
    assert len(images) == 4
    assert images[0].get_ylabel() == "original"
    assert images[2].get_ylabel() == "predicted from touch"
    assert [images[0].get_title(), images[1].get_title()] == ["a", "b"]
    arrays = [np.asarray(ax.images[0].get_array()) for ax in images]
    assert np.any(arrays[0] != arrays[2])  # sample a: original differs from the prediction
    np.testing.assert_array_equal(arrays[1], arrays[3])  # sample b: the same configuration
    assert_png(fig, tmp_path / "predictions.png")
    with pytest.raises(ValueError, match=r"\(35,\)"):
        mr.plot_backward_predictions(session_config, [(np.zeros(35), np.zeros(16))])
