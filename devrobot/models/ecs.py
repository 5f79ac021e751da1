"""ECS classifiers of seed 003 (SPEC 6.7): the Keras CNN, its numpy forward pass, and QDA.

CNN (``ECSCNN``, ``build_cnn``): input one 15 x W frame (W = 33 with SWF, 19 without; see
``devrobot.data.ecs_features``) as a 1-channel image; two blocks of [3x3 conv (8, then 16
filters), ReLU, 2x2 max-pool], flatten, dropout 0.5, dense softmax over the 9 classes; Adam
with learning rate 0.001, batch size 12, 15 epochs (the paper's values).

Parameter counts: the paper's 2985 (with SWF) and 2121 (without) come out exactly with
``"valid"`` padding in both convolutions and flooring 2x2 pools (Keras' defaults):
15x33 -> conv 13x31x8 -> pool 6x15 -> conv 4x13x16 -> pool 2x6x16 = 192 -> dense 9:
80 + 1168 + 9 * 193 = 2985; 15x19 -> 13x17 -> 6x8 -> 4x6 -> 2x3x16 = 96: 80 + 1168 + 9 * 97 =
2121 ("same" padding would give 4713 and 2985: only "valid" fits the pair).
``cnn_parameter_count`` computes it, and ``build_cnn`` asserts Keras agrees.

Inputs are standardized per cell (section x channel) with the training frames' mean and
standard deviation (a cell constant in training gets scale 1), fitted in ``fit`` on the training
frames only; the paper shows normalized inputs (its Fig. 4a) without saying how.

Live inference (``NumpyCNN``): the trained weights in plain numpy (im2col gathers with indices
computed once per input width, matrix products, ReLU, reshape max-pools): the same
probabilities as Keras (float64 here, float32 there; asserted to 1e-5 in the tests) in tens of
microseconds per single frame, where one eager Keras call costs milliseconds.

Files (no pickle): ``ECSCNN.save(path.keras)`` writes the native Keras archive, a JSON sidecar
``path.keras.json`` (parameters, input width, standardization, history) and the numpy weights
``path.npz`` (``NumpyCNN.load``, read with ``allow_pickle=False``; a JSON header entry names the
format). ``ECSCNN.load`` reads all three and checks that they agree.

QDA (``ECSQDA``): scikit-learn's ``QuadraticDiscriminantAnalysis`` with its defaults on the
flattened frames. Two departures the data force, both decided on the training frames only:
columns constant over the training frames (SA-II of a section never in contact is zeroed by
Algorithm 1) are dropped, since scikit-learn >= 1.6 refuses a rank-deficient class covariance
instead of warning as the paper's version did; and if a class covariance is still rank
deficient (or, since scikit-learn 1.9, a class has fewer frames than features), the first
settings of ``QDA_FALLBACKS`` that fit are used (a small ``reg_param``, then Ledoit-Wolf
shrinkage, then fixed shrinkage), on standardized columns (QDA is affine invariant, so
standardizing changes nothing when the defaults fit). ``settings_`` says which were used
({}: the defaults). With the paper's 26,000 frames per class and 285 columns the defaults fit.
"""

from __future__ import annotations

import json
import numbers
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from devrobot.data.ecs_features import ECS_CLASSES, N_SECTIONS
from devrobot.io.atomic import atomic_write_bytes
from devrobot.models.persist import ModelFileError, check_header, save_keras_atomic
from devrobot.models.touch_filter import _keras, _quiet_tensorflow, load_keras_model, sidecar_path
from devrobot.progress import Progress, current

__all__ = [
    "CNN_PARAMS",
    "ECSCNN",
    "ECSQDA",
    "NumpyCNN",
    "QDA_FALLBACKS",
    "build_cnn",
    "check_frames",
    "cnn_parameter_count",
]

N_CLASSES = len(ECS_CLASSES)
CONV_FILTERS = (8, 16)
KERNEL = 3
POOL = 2
DROPOUT = 0.5
CNN_PARAMS = {33: 2985, 19: 2121}
"""The paper's trainable parameter counts by input width (with SWF, without)."""
QDA_FALLBACKS: tuple[dict[str, Any], ...] = (
    {},  # scikit-learn's defaults
    *({"reg_param": r} for r in (1e-6, 1e-4, 1e-2, 1e-1)),
    {"solver": "eigen", "shrinkage": "auto"},  # fewer frames of a class than features
    *({"solver": "eigen", "shrinkage": r} for r in (0.01, 0.1, 0.5)),
)
"""QDA settings tried in order until one fits (the first is the defaults)."""
FORMAT_NAME = "devrobot-ecs-cnn"
NUMPY_FORMAT = "devrobot-ecs-cnn-numpy"
FORMAT_VERSION = 1
_HEADER_KEY = "__header__"
_WEIGHT_NAMES = ("conv1_kernel", "conv1_bias", "conv2_kernel", "conv2_bias", "dense_kernel",
                 "dense_bias")  # fmt: skip


def check_frames(X, what: str = "frames") -> np.ndarray:
    """(n, 15, W) float64 frames; errors say the expected shape. W >= 14 (two conv blocks)."""
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 3 or X.shape[1] != N_SECTIONS or X.shape[2] < 14:
        raise ValueError(
            f"{what} have shape {X.shape}; expected (n, {N_SECTIONS}, W) with W = 33 (with SWF), "
            f"19 (without) or 14 (SWF only)"
        )
    if not np.isfinite(X).all():
        raise ValueError(f"{what} hold non-finite values")
    return X


def _block_out(size: int) -> int:
    """Size after a valid 3x3 conv and a flooring 2x2 pool."""
    return (size - KERNEL + 1) // POOL


def cnn_parameter_count(width: int, height: int = N_SECTIONS, n_classes: int = N_CLASSES) -> int:
    """Trainable parameters of the CNN for a height x width input (valid padding)."""
    h, w = _block_out(_block_out(height)), _block_out(_block_out(width))
    c1, c2 = CONV_FILTERS
    conv = (KERNEL * KERNEL * 1 + 1) * c1 + (KERNEL * KERNEL * c1 + 1) * c2
    return conv + (h * w * c2 + 1) * n_classes


def build_cnn(
    width: int,
    *,
    learning_rate: float = 1e-3,
    n_classes: int = N_CLASSES,
    steps_per_execution: int = 1,
):
    """The compiled Keras CNN for 15 x `width` frames; asserts the trainable parameter count.

    `steps_per_execution`: optimizer steps per compiled call (Keras' compile argument): the
    same updates in the same order, with less Python and dispatch per step.
    """
    keras = _keras()
    layers = keras.layers
    model = keras.Sequential(
        [
            keras.Input(shape=(N_SECTIONS, width, 1), name="frame"),
            layers.Conv2D(
                CONV_FILTERS[0], KERNEL, padding="valid", activation="relu", name="conv1"
            ),  # fmt: skip
            layers.MaxPooling2D(POOL, name="pool1"),
            layers.Conv2D(
                CONV_FILTERS[1], KERNEL, padding="valid", activation="relu", name="conv2"
            ),  # fmt: skip
            layers.MaxPooling2D(POOL, name="pool2"),
            layers.Flatten(name="flatten"),
            layers.Dropout(DROPOUT, name="dropout"),
            layers.Dense(n_classes, activation="softmax", name="ecs"),
        ],
        name="ecs_cnn",
    )
    expected = cnn_parameter_count(width, n_classes=n_classes)
    trainable = int(sum(int(np.prod(w.shape)) for w in model.trainable_weights))
    if trainable != expected:  # a Keras change of padding or pooling defaults would show here
        raise AssertionError(f"CNN for 15x{width} has {trainable} parameters, expected {expected}")
    model.compile(
        optimizer=keras.optimizers.Adam(learning_rate=float(learning_rate)),
        loss="sparse_categorical_crossentropy",
        metrics=["accuracy"],
        steps_per_execution=int(steps_per_execution),
    )
    return model


def _standardization(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = X.mean(axis=0)
    scale = X.std(axis=0)
    return mean, np.where(scale > 1e-12, scale, 1.0)


def _check_labels(y, n: int) -> np.ndarray:
    y = np.asarray(y)
    if y.shape != (n,):
        raise ValueError(f"labels have shape {y.shape}; expected ({n},), one per frame")
    if y.dtype.kind not in "iu" or y.size and (y.min() < 0 or y.max() >= N_CLASSES):
        raise ValueError(f"labels must be class indices 0..{N_CLASSES - 1} (ECS_CLASSES)")
    return y.astype(np.int64)


class ECSCNN(ClassifierMixin, BaseEstimator):
    """The seed-003 CNN as a scikit-learn classifier over (n, 15, W) frames, labels 0..8.

    Parameters: epochs (15), batch_size (12), learning_rate (0.001), random_state (int seeds
    ``keras.utils.set_random_seed`` and TensorFlow op determinism, as the touch filter does;
    None seeds nothing), verbose (Keras verbosity), steps_per_execution (64: optimizer steps
    per compiled call; the updates are the same, a step of batch 12 costs 2-4x less on two CPU
    cores, see benchmarks/README.md).

    Attributes: model_ (compiled keras.Model), mean_ / scale_ (15, W) standardization,
    history_ (per-epoch "loss", "accuracy"), classes_ (0..8), width_ (W).
    """

    def __init__(self, epochs=15, batch_size=12, learning_rate=1e-3, random_state=None,
                 verbose=0, steps_per_execution=64):  # fmt: skip
        self.steps_per_execution = steps_per_execution
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.random_state = random_state
        self.verbose = verbose

    def _check_params(self) -> None:
        for name in ("epochs", "batch_size", "steps_per_execution"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if not isinstance(self.learning_rate, numbers.Real) or not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be a positive number, got {self.learning_rate!r}")
        seed = self.random_state
        if seed is not None and (not isinstance(seed, numbers.Integral) or seed < 0):
            raise ValueError(f"random_state must be None or a non-negative int, got {seed!r}")

    def fit(self, X, y, progress: Progress | None = None):
        """Train on frames X (n, 15, W) and class indices y (n,); returns self.

        ``progress(done, epochs)`` is called after each epoch (see ``devrobot.progress``).
        """
        self._check_params()
        X = check_frames(X)
        y = _check_labels(y, X.shape[0])
        keras = _keras()
        progress = current(progress)
        with _quiet_tensorflow():
            if self.random_state is not None:
                import tensorflow as tf

                keras.utils.set_random_seed(int(self.random_state))
                tf.config.experimental.enable_op_determinism()
            self.mean_, self.scale_ = _standardization(X)
            model = build_cnn(X.shape[2], learning_rate=self.learning_rate,
                              steps_per_execution=self.steps_per_execution)  # fmt: skip
            callbacks = []
            if progress is not None:
                epochs = int(self.epochs)
                callbacks.append(
                    keras.callbacks.LambdaCallback(
                        on_epoch_end=lambda epoch, logs: progress(epoch + 1, epochs)
                    )
                )
            history = model.fit(
                self._inputs(X), y, epochs=int(self.epochs), batch_size=int(self.batch_size),
                shuffle=True, verbose=self.verbose, callbacks=callbacks,
            )  # fmt: skip
        self.model_ = model
        self.history_ = {k: [float(v) for v in vals] for k, vals in history.history.items()}
        self.classes_ = np.arange(N_CLASSES)
        self.width_ = int(X.shape[2])
        self.n_features_in_ = int(N_SECTIONS * X.shape[2])
        return self

    def _inputs(self, X: np.ndarray) -> np.ndarray:
        return ((X - self.mean_) / self.scale_)[..., None].astype(np.float32)

    def predict_proba(self, X, batch_size: int = 8192) -> np.ndarray:
        """(n, 9) class probabilities (Keras, batched; for one live frame use ``numpy_model``)."""
        check_is_fitted(self, "model_")
        X = check_frames(X)
        if X.shape[2] != self.width_:
            raise ValueError(
                f"frames are 15x{X.shape[2]}; this model was trained on 15x{self.width_}"
            )
        inputs = self._inputs(X)
        out = np.empty((X.shape[0], N_CLASSES), dtype=np.float64)
        for start in range(0, X.shape[0], batch_size):
            block = inputs[start : start + batch_size]
            out[start : start + block.shape[0]] = np.asarray(self.model_(block, training=False))
        return out

    def predict(self, X) -> np.ndarray:
        return np.argmax(self.predict_proba(X), axis=1)

    @property
    def n_parameters(self) -> int:
        check_is_fitted(self, "model_")
        return int(sum(int(np.prod(w.shape)) for w in self.model_.trainable_weights))

    def numpy_weights(self) -> dict[str, np.ndarray]:
        """The trained weights and the standardization as float64 arrays (``NumpyCNN``)."""
        check_is_fitted(self, "model_")
        conv1, conv2, dense = (self.model_.get_layer(n) for n in ("conv1", "conv2", "ecs"))
        arrays = [*conv1.get_weights(), *conv2.get_weights(), *dense.get_weights()]
        weights = {name: np.asarray(a, dtype=np.float64) for name, a in zip(_WEIGHT_NAMES, arrays)}
        weights["mean"] = np.asarray(self.mean_, dtype=np.float64)
        weights["scale"] = np.asarray(self.scale_, dtype=np.float64)
        return weights

    def numpy_model(self) -> NumpyCNN:
        return NumpyCNN(self.numpy_weights())

    # ------------------------------------------------------------------ files
    def save(self, path, metadata: dict[str, Any] | None = None) -> Path:
        """Write ``path`` (.keras), its sidecar ``path.json`` and the numpy weights ``.npz``."""
        check_is_fitted(self, "model_")
        path = Path(path)
        if path.suffix != ".keras":
            raise ValueError(f"{path}: an ECS CNN file must end in .keras")
        header = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "params": self.get_params(deep=False),
            "width": self.width_,
            "classes": list(ECS_CLASSES),
            "parameters": self.n_parameters,
            "mean": self.mean_.tolist(),
            "scale": self.scale_.tolist(),
            "history": self.history_,
            "keras_version": _keras().__version__,
            "metadata": metadata or {},
        }
        save_keras_atomic(self.model_, path, header, sidecar_path(path))
        self.numpy_model().save(path.with_suffix(".npz"), metadata=metadata)
        return path

    @classmethod
    def load(cls, path) -> ECSCNN:
        """Read a model written by ``save``; ``ModelFileError`` names a missing or bad file."""
        path = Path(path)
        side = sidecar_path(path)
        for needed in (path, side):
            if not needed.is_file():
                raise ModelFileError(f"{needed}: ECS CNN file is missing")
        try:
            header = json.loads(side.read_text(encoding="utf-8"))
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            raise ModelFileError(f"{side}: corrupt ECS CNN sidecar: {exc}") from exc
        check_header(header, side, FORMAT_NAME, FORMAT_VERSION, "ECS CNN")
        try:
            estimator = cls(**header["params"])
            width = int(header["width"])
            mean = np.asarray(header["mean"], dtype=np.float64)
            scale = np.asarray(header["scale"], dtype=np.float64)
            history = {str(k): [float(v) for v in vals] for k, vals in header["history"].items()}
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{side}: invalid ECS CNN sidecar: {exc}") from exc
        if mean.shape != (N_SECTIONS, width) or scale.shape != mean.shape:
            raise ModelFileError(f"{side}: standardization is not 15x{width}")
        model = load_keras_model(path, "ECS CNN")
        shape = tuple(model.inputs[0].shape)[1:]
        if shape != (N_SECTIONS, width, 1):
            raise ModelFileError(
                f"{path}: model input {shape} does not match the sidecar's 15x{width}"
            )
        estimator.model_ = model
        estimator.mean_, estimator.scale_ = mean, scale
        estimator.history_ = history
        estimator.classes_ = np.arange(N_CLASSES)
        estimator.width_ = width
        estimator.n_features_in_ = N_SECTIONS * width
        return estimator


class NumpyCNN:
    """The trained CNN's forward pass in numpy (inference mode: dropout off).

    `weights`: ``ECSCNN.numpy_weights()``: conv1_kernel (3, 3, 1, 8), conv1_bias (8,),
    conv2_kernel (3, 3, 8, 16), conv2_bias (16,), dense_kernel (F, 9), dense_bias (9,),
    mean / scale (15, W). ``predict_proba`` takes one frame (15, W) or a batch (n, 15, W).
    """

    def __init__(self, weights: dict[str, np.ndarray]) -> None:
        missing = [n for n in (*_WEIGHT_NAMES, "mean", "scale") if n not in weights]
        if missing:
            raise ValueError(f"numpy CNN weights lack {missing}")
        w = {k: np.asarray(v, dtype=np.float64) for k, v in weights.items()}
        self.mean, self.scale = w["mean"], w["scale"]
        if (
            self.mean.ndim != 2
            or self.mean.shape[0] != N_SECTIONS
            or self.scale.shape != self.mean.shape
        ):
            raise ValueError(
                f"mean / scale must be (15, W), got {self.mean.shape}, {self.scale.shape}"
            )
        height, width = self.mean.shape
        c1, c2 = CONV_FILTERS
        if w["conv1_kernel"].shape != (KERNEL, KERNEL, 1, c1) or w["conv2_kernel"].shape != (
            KERNEL, KERNEL, c1, c2,
        ):  # fmt: skip
            raise ValueError("conv kernels must be (3, 3, 1, 8) and (3, 3, 8, 16)")
        self.inv_scale = 1.0 / self.scale
        self.k1 = w["conv1_kernel"].reshape(KERNEL * KERNEL, c1)  # rows in (dy, dx) order
        self.b1 = w["conv1_bias"]
        self.k2 = w["conv2_kernel"].reshape(KERNEL * KERNEL * c1, c2)  # rows (dy, dx, channel)
        self.b2 = w["conv2_bias"]
        self.kd, self.bd = w["dense_kernel"], w["dense_bias"]
        # conv1 im2col: (13 * (W-2), 9) indices into the flat 15*W frame
        self.h1, self.w1 = height - KERNEL + 1, width - KERNEL + 1
        self.idx1 = _patch_index(height, width, 1)
        self.p1h, self.p1w = self.h1 // POOL, self.w1 // POOL
        self.h2, self.w2 = self.p1h - KERNEL + 1, self.p1w - KERNEL + 1
        self.idx2 = _patch_index(self.p1h, self.p1w, c1)
        self.p2h, self.p2w = self.h2 // POOL, self.w2 // POOL
        flat = self.p2h * self.p2w * c2
        if self.kd.shape != (flat, N_CLASSES):
            raise ValueError(
                f"dense kernel is {self.kd.shape}; a 15x{width} input needs ({flat}, 9)"
            )
        self.weights = w

    @property
    def width(self) -> int:
        return int(self.mean.shape[1])

    def predict_proba(self, frames) -> np.ndarray:
        """(9,) probabilities for one (15, W) frame, (n, 9) for a batch."""
        x = np.asarray(frames, dtype=np.float64)
        single = x.ndim == 2
        if single:
            x = x[None]
        if x.shape[1:] != self.mean.shape:
            raise ValueError(f"frames are {x.shape[1:]}; this model takes {self.mean.shape}")
        n = x.shape[0]
        c1, c2 = CONV_FILTERS
        z = ((x - self.mean) * self.inv_scale).reshape(n, -1)
        a = np.maximum(z[:, self.idx1] @ self.k1 + self.b1, 0.0)  # conv1 + ReLU
        a = a.reshape(n, self.h1, self.w1, c1)[:, : 2 * self.p1h, : 2 * self.p1w]
        a = a.reshape(n, self.p1h, 2, self.p1w, 2, c1).max(axis=(2, 4)).reshape(n, -1)  # pool1
        b = np.maximum(a[:, self.idx2] @ self.k2 + self.b2, 0.0)  # conv2 + ReLU
        b = b.reshape(n, self.h2, self.w2, c2)[:, : 2 * self.p2h, : 2 * self.p2w]
        b = b.reshape(n, self.p2h, 2, self.p2w, 2, c2).max(axis=(2, 4)).reshape(n, -1)  # pool2
        logits = b @ self.kd + self.bd
        logits -= logits.max(axis=1, keepdims=True)
        p = np.exp(logits)
        p /= p.sum(axis=1, keepdims=True)  # softmax
        return p[0] if single else p

    def predict(self, frames) -> np.ndarray | int:
        p = self.predict_proba(frames)
        return int(np.argmax(p)) if p.ndim == 1 else np.argmax(p, axis=1)

    def save(self, path, metadata: dict[str, Any] | None = None) -> Path:
        """Write the weights as ``.npz`` with a JSON header entry (no pickle), atomically."""
        import io

        header = {
            "format": NUMPY_FORMAT,
            "format_version": FORMAT_VERSION,
            "width": self.width,
            "classes": list(ECS_CLASSES),
            "metadata": metadata or {},
        }
        arrays = dict(self.weights)
        arrays[_HEADER_KEY] = np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        return atomic_write_bytes(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path) -> NumpyCNN:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as archive:
                arrays = {name: archive[name] for name in archive.files}
        except (OSError, ValueError) as exc:
            raise ModelFileError(f"{path}: cannot read ECS CNN weights: {exc}") from exc
        if _HEADER_KEY not in arrays:
            raise ModelFileError(f"{path}: not a devrobot ECS CNN weights file (no header)")
        try:
            header = json.loads(bytes(arrays.pop(_HEADER_KEY)).decode("utf-8"))
        except (ValueError, UnicodeDecodeError) as exc:
            raise ModelFileError(f"{path}: corrupt ECS CNN weights header: {exc}") from exc
        check_header(header, path, NUMPY_FORMAT, FORMAT_VERSION, "ECS CNN weights")
        try:
            return cls(arrays)
        except ValueError as exc:
            raise ModelFileError(f"{path}: {exc}") from exc


def _patch_index(height: int, width: int, channels: int) -> np.ndarray:
    """(out_h * out_w, 9 * channels) flat indices of every valid 3x3 patch of a (h, w, c) map,
    each row in (dy, dx, channel) order (Keras' kernel layout)."""
    out_h, out_w = height - KERNEL + 1, width - KERNEL + 1
    oy, ox = np.meshgrid(np.arange(out_h), np.arange(out_w), indexing="ij")
    dy, dx, ch = np.meshgrid(
        np.arange(KERNEL), np.arange(KERNEL), np.arange(channels), indexing="ij"
    )
    rows = oy.reshape(-1, 1) + dy.reshape(1, -1)
    cols = ox.reshape(-1, 1) + dx.reshape(1, -1)
    return ((rows * width + cols) * channels + ch.reshape(1, -1)).astype(np.intp)


class ECSQDA(ClassifierMixin, BaseEstimator):
    """scikit-learn QDA (defaults) on flattened (n, 15, W) frames; see the module docstring.

    Attributes: qda_ (the fitted QuadraticDiscriminantAnalysis), columns_ (kept flat columns),
    mean_ / scale_ (their standardization), settings_ ({} unless a fallback was needed),
    classes_, width_, and qda_means_ / qda_priors_ / qda_rotations_ / qda_scalings_ /
    qda_ranks_ (the QDA as arrays, so that ``devrobot.models.persist.save_model`` writes it
    without pickle and ``load_model`` rebuilds it).
    """

    def fit(self, X, y):
        # the products are small (<= 495 columns): BLAS threads only add overhead, and on a
        # busy 2-core machine they make QDA 10-30x slower
        with threadpool_limits(limits=1, user_api="blas"):
            return self._fit(X, y)

    def _fit(self, X, y):
        from sklearn.discriminant_analysis import QuadraticDiscriminantAnalysis

        X = check_frames(X)
        y = _check_labels(y, X.shape[0])
        flat = X.reshape(X.shape[0], -1)
        spread = flat.std(axis=0)
        columns = np.flatnonzero(spread > 1e-12)
        if columns.size == 0:
            raise ValueError("every feature is constant over the training frames")
        kept = flat[:, columns]
        self.mean_ = kept.mean(axis=0)
        self.scale_ = kept.std(axis=0)
        z = (kept - self.mean_) / self.scale_
        last: Exception | None = None
        fallbacks = QDA_FALLBACKS
        smallest_class = int(np.bincount(y)[np.unique(y)].min())
        if smallest_class <= z.shape[1]:  # the svd solver refuses it: skip its tries
            fallbacks = tuple(f for f in QDA_FALLBACKS if f.get("solver") == "eigen")
        for settings in fallbacks:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # collinearity warnings on the way up
                    qda = QuadraticDiscriminantAnalysis(**settings).fit(z, y)
            except (np.linalg.LinAlgError, ValueError) as exc:
                last = exc
                continue
            self.qda_, self.settings_ = qda, dict(settings)
            break
        else:
            raise ValueError(f"QDA fails even with {fallbacks[-1]}: {last}")
        self.columns_ = columns
        self.classes_ = qda.classes_
        self.width_ = int(X.shape[2])
        self.n_features_in_ = int(flat.shape[1])
        self._export_qda()
        return self

    def _export_qda(self) -> None:
        """The fitted scikit-learn QDA as arrays (``devrobot.models.persist`` stores them; no
        pickle): means, priors, and per class the rotation (d, r_k) and scalings (r_k,),
        padded to the largest rank with zero columns / ones (which add nothing to the
        decision function; ``qda_ranks_`` cuts them off again on load)."""
        qda = self.qda_
        ranks = np.array([s.shape[0] for s in qda.scalings_], dtype=np.int64)
        d, r = qda.means_.shape[1], int(ranks.max())
        rotations = np.zeros((len(ranks), d, r))
        scalings = np.ones((len(ranks), r))
        for k, (rot, sc) in enumerate(zip(qda.rotations_, qda.scalings_)):
            rotations[k, :, : rot.shape[1]] = rot
            scalings[k, : sc.shape[0]] = sc
        self.qda_means_, self.qda_priors_ = np.asarray(qda.means_), np.asarray(qda.priors_)
        self.qda_rotations_, self.qda_scalings_, self.qda_ranks_ = rotations, scalings, ranks

    def _restore_after_load(self) -> None:
        """Rebuild the scikit-learn QDA from the arrays of ``_export_qda`` (after load)."""
        from sklearn.discriminant_analysis import QuadraticDiscriminantAnalysis

        qda = QuadraticDiscriminantAnalysis(**self.settings_)
        ranks = [int(r) for r in np.atleast_1d(self.qda_ranks_)]
        qda.classes_ = np.asarray(self.classes_)
        qda.priors_ = np.asarray(self.qda_priors_)
        qda.means_ = np.asarray(self.qda_means_)
        qda.n_features_in_ = int(qda.means_.shape[1])
        qda.rotations_ = [self.qda_rotations_[k, :, :r] for k, r in enumerate(ranks)]
        qda.scalings_ = [self.qda_scalings_[k, :r] for k, r in enumerate(ranks)]
        self.qda_ = qda
        self.width_ = int(self.width_)
        self.n_features_in_ = int(self.n_features_in_)

    def _z(self, X) -> np.ndarray:
        check_is_fitted(self, "qda_")
        X = check_frames(X)
        if X.shape[2] != self.width_:
            raise ValueError(
                f"frames are 15x{X.shape[2]}; this model was trained on 15x{self.width_}"
            )
        return (X.reshape(X.shape[0], -1)[:, self.columns_] - self.mean_) / self.scale_

    def predict_proba(self, X) -> np.ndarray:
        """(n, 9) probabilities (classes absent from training get 0)."""
        with np.errstate(all="ignore"), threadpool_limits(limits=1, user_api="blas"):
            p = self.qda_.predict_proba(self._z(X))
        p = np.nan_to_num(p, nan=0.0)
        out = np.zeros((p.shape[0], N_CLASSES))
        out[:, self.classes_] = p
        return out

    def predict(self, X) -> np.ndarray:
        with np.errstate(all="ignore"), threadpool_limits(limits=1, user_api="blas"):
            return self.qda_.predict(self._z(X)).astype(np.int64)
