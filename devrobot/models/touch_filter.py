"""Touch filter (SPEC 6.4, seed 001 section 6.2): a Keras MLP that says touch / no touch.

The thesis filter is a multi-layer perceptron 32 -> 64 -> 70 -> 1 on both arms' 16 normalized
joints (left arm then right), trained on the binary label "any skin chip touched" with an 80:20
train/test split for 250 epochs (thesis: train 98-99 %, test about 90 %). The seed does not name
the hidden activation, so the hidden layers use ReLU; the output is one sigmoid unit
p(touch | x), trained with binary cross-entropy and Adam.

Determinism: with an int ``random_state``, ``fit`` calls ``keras.utils.set_random_seed`` (Python,
numpy and TensorFlow seeds: weight init, shuffling, the validation split) and
``tf.config.experimental.enable_op_determinism()``. Seeding alone fixes the random numbers;
bitwise-identical weights across runs also need deterministic kernels, which only
``enable_op_determinism`` guarantees (it is process-wide and stays on, so it also applies to any
other TensorFlow model trained later in the same process). ``random_state=None`` seeds nothing.

Inference is batched: ``predict_proba`` calls the model once per block of up to
``INFERENCE_BLOCK`` rows (``model_(X, training=False)``), never once per sample.

Files (``save`` / ``TouchFilter.load``): ``<name>.keras``, the native Keras archive (weights,
architecture, compiled optimizer), plus the JSON sidecar ``<name>.keras.json``::

    {"format": "devrobot-touch-filter", "format_version": 1,
     "class": "devrobot.models.touch_filter.TouchFilter", "params": {...get_params()...},
     "classes": [...], "n_features_in": 32, "history": {...}, "keras_version": "...",
     "metadata": {...}}

No pickle: the archive is loaded with Keras' ``safe_mode=True`` (no lambda deserialization).

TensorFlow's start-up chatter: this module is the one place that imports TensorFlow (through
``_keras``). Before the import it sets ``TF_CPP_MIN_LOG_LEVEL=2`` (TensorFlow's C++ INFO and
WARNING lines off, errors kept) unless the environment already sets it, and while TensorFlow
starts and trains it drops the few start-up lines that say nothing about the run and that the
level does not reach (``_TF_STARTUP_NOISE``: the absl pre-init notice, oneDNN and CPU-feature
notes, ``failed call to cuInit`` on a machine without a usable GPU, the ``NodeDef mentions
attribute`` version note); every other line of the process's stderr passes unchanged.
``TF_CPP_MIN_LOG_LEVEL=0`` in the environment shows TensorFlow's output unfiltered.
"""

from __future__ import annotations

import json
import numbers
import os
import re
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from devrobot.icub import SKIN_PARTS
from devrobot.models.persist import ModelFileError, check_header, save_keras_atomic
from devrobot.progress import Progress, current

__all__ = [
    "FORMAT_VERSION",
    "INFERENCE_BLOCK",
    "TouchFilter",
    "sidecar_path",
    "touch_labels_from_dataset",
]

FORMAT_NAME = "devrobot-touch-filter"
FORMAT_VERSION = 1
INFERENCE_BLOCK = 65536
"""Rows per model call in ``predict_proba``."""
HIDDEN_ACTIVATION = "relu"
_KERAS_SUFFIX = ".keras"


_TF_STARTUP_NOISE = re.compile(
    rb"All log messages before absl::InitializeLog\(\) is called are written to STDERR"
    rb"|oneDNN custom operations are on"
    rb"|This TensorFlow binary is optimized to use available CPU instructions"
    rb"|To enable the following instructions: .*rebuild TensorFlow"
    rb"|failed call to cuInit"
    rb"|NodeDef mentions attribute \S+ which is not in the op definition"
)
"""TensorFlow start-up lines that carry no information about the run (dropped from stderr)."""
_TF_NOISE_CONTINUATION = re.compile(rb"^\s*$|^=== Source Location Trace|^\s*\S+\.(cc|h):\d+\s*$")
"""Lines that continue a dropped message (cuInit's source location trace)."""


def _keras():
    """Import Keras lazily, so importing devrobot.models stays cheap (and TensorFlow quiet)."""
    if "keras" not in sys.modules:
        os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
        with _quiet_tensorflow():
            import keras
    import keras

    return keras


@contextmanager
def _quiet_tensorflow() -> Iterator[None]:
    """Pass the process's stderr (file descriptor 2) through a thread that drops the lines of
    ``_TF_STARTUP_NOISE`` (TensorFlow's C++ code writes to the descriptor, not to sys.stderr);
    a no-op when ``TF_CPP_MIN_LOG_LEVEL`` is 0 or the descriptor is unusable."""
    if os.environ.get("TF_CPP_MIN_LOG_LEVEL") == "0":
        yield
        return
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield
        return
    read_end, write_end = os.pipe()
    os.dup2(write_end, 2)
    os.close(write_end)
    pump = threading.Thread(target=_forward_stderr, args=(read_end, saved), daemon=True)
    pump.start()
    try:
        yield
    finally:
        try:
            sys.stderr.flush()
        finally:
            os.dup2(saved, 2)  # closes the pipe's last write end: the pump reads to EOF
            pump.join(timeout=10.0)
            os.close(saved)


def _forward_stderr(read_end: int, out: int) -> None:
    """Copy whole lines from `read_end` to `out` except TensorFlow's start-up noise; a partial
    line with a carriage return (a progress bar redraw) goes through at once."""

    def write(data: bytes) -> None:
        while data:
            data = data[os.write(out, data) :]

    pending, dropping = b"", False
    with open(read_end, "rb", buffering=0) as source:
        try:
            while chunk := source.read(65536):
                *lines, pending = (pending + chunk).split(b"\n")
                for line in lines:
                    if _TF_STARTUP_NOISE.search(line):
                        dropping = True
                    elif not (dropping and _TF_NOISE_CONTINUATION.match(line)):
                        dropping = False
                        write(line + b"\n")
                if b"\r" in pending:
                    write(pending)
                    pending = b""
            write(pending)
        except OSError:  # the saved descriptor went away: nothing left to forward to
            pass


def load_keras_model(path: Path, what: str):
    """A `.keras` file loaded in Keras' safe mode (no code runs); ModelFileError naming the
    file and `what` it should hold when the archive is damaged."""
    keras = _keras()
    try:
        with _quiet_tensorflow():
            return keras.saving.load_model(path, compile=True, safe_mode=True)
    except Exception as exc:  # Keras raises many types for damaged archives
        raise ModelFileError(f"{path}: cannot read {what} ({type(exc).__name__}: {exc})") from None


def sidecar_path(path: str | os.PathLike[str]) -> Path:
    """The JSON sidecar beside a ``.keras`` file: ``filter.keras`` -> ``filter.keras.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def touch_labels_from_dataset(dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, y, split)`` for the filter from a ``devrobot.io.dataset_files.Dataset``.

    X: (n, 32) float64 normalized joints, left arm then right (``dataset.normalized_joints``);
    y: (n,) int64, 1 where any chip of any skin part is touched, else 0; split: (n,) str, the
    dataset's ``split`` column ("train" / "test"). All three come from the same rows of the same
    frame, so a label is never paired with another row's joints.
    """
    X = np.asarray(dataset.normalized_joints, dtype=np.float64)
    touched = np.zeros(len(dataset.frame), dtype=bool)
    for part in SKIN_PARTS:
        touched |= np.asarray(dataset.chips(part)).any(axis=1)
    split = dataset.frame["split"].to_numpy(dtype=str)
    if not (X.shape[0] == touched.shape[0] == split.shape[0]):
        raise ValueError(
            f"dataset rows disagree: {X.shape[0]} joint rows, {touched.shape[0]} chip rows, "
            f"{split.shape[0]} split values"
        )
    return X, touched.astype(np.int64), split


class TouchFilter(ClassifierMixin, BaseEstimator):
    """Keras MLP touch / no-touch classifier (SPEC 6.4).

    Parameters
    ----------
    hidden : widths of the hidden layers (ReLU), default (64, 70) as in the thesis.
    epochs : training epochs (thesis: 250).
    batch_size : mini-batch size for Adam.
    learning_rate : Adam learning rate.
    validation_fraction : in [0, 1); this fraction of the training rows, drawn at random
        (seeded by ``random_state``), is held out and reported per epoch in ``history_``
        ("val_loss", "val_accuracy"). 0 trains on everything.
    random_state : int or None; see the module docstring on determinism.
    verbose : Keras verbosity during ``fit`` (0 silent).

    Attributes
    ----------
    model_ : the compiled ``keras.Model`` (input n_features_in_, one sigmoid output).
    history_ : dict of per-epoch lists of floats: "loss", "accuracy" (and "val_loss",
        "val_accuracy" with a validation fraction).
    classes_ : (2,) the sorted labels; the sigmoid output is p(classes_[1]).
    n_features_in_ : input width (32 for the thesis filter).
    """

    def __init__(
        self,
        hidden=(64, 70),
        epochs=250,
        batch_size=32,
        learning_rate=1e-3,
        validation_fraction=0.0,
        random_state=None,
        verbose=0,
    ):
        self.hidden = hidden
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.validation_fraction = validation_fraction
        self.random_state = random_state
        self.verbose = verbose

    # ------------------------------------------------------------------ validation
    def _check_params(self) -> tuple[int, ...]:
        if isinstance(self.hidden, str | bytes) or not hasattr(self.hidden, "__iter__"):
            raise ValueError(f"hidden must be a sequence of positive ints, got {self.hidden!r}")
        hidden = tuple(self.hidden)
        if not all(
            isinstance(h, numbers.Integral) and not isinstance(h, bool) and h >= 1 for h in hidden
        ):
            raise ValueError(f"hidden must be a sequence of positive ints, got {self.hidden!r}")
        for name in ("epochs", "batch_size"):
            value = getattr(self, name)
            if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if not isinstance(self.learning_rate, numbers.Real) or not self.learning_rate > 0:
            raise ValueError(f"learning_rate must be a positive number, got {self.learning_rate!r}")
        fraction = self.validation_fraction
        if not isinstance(fraction, numbers.Real) or not 0.0 <= fraction < 1.0:
            raise ValueError(f"validation_fraction must be in [0, 1), got {fraction!r}")
        if self.random_state is not None and (
            not isinstance(self.random_state, numbers.Integral)
            or isinstance(self.random_state, bool)
            or self.random_state < 0
        ):
            raise ValueError(
                f"random_state must be None or a non-negative int, got {self.random_state!r}"
            )
        return tuple(int(h) for h in hidden)

    def _build_model(self, n_features: int, hidden: tuple[int, ...]):
        keras = _keras()
        layers = [keras.Input(shape=(n_features,), name="joints")]
        for index, width in enumerate(hidden):
            layers.append(
                keras.layers.Dense(width, activation=HIDDEN_ACTIVATION, name=f"hidden_{index}")
            )
        layers.append(keras.layers.Dense(1, activation="sigmoid", name="touch"))
        model = keras.Sequential(layers, name="touch_filter")
        model.compile(
            optimizer=keras.optimizers.Adam(learning_rate=float(self.learning_rate)),
            loss="binary_crossentropy",
            metrics=["accuracy"],
        )
        return model

    # ------------------------------------------------------------------ fitting
    def fit(self, X, y, progress: Progress | None = None):
        """Train the MLP on (X, y) with two classes; returns self.

        ``progress(done, epochs)`` (see ``devrobot.progress``; default: the enclosing
        ``reporting`` block's) is called after each Keras epoch; it does not change the result.
        """
        hidden = self._check_params()
        X, y = validate_data(self, X, y, dtype=np.float64, ensure_min_samples=2)
        check_classification_targets(y)
        classes, y_index = np.unique(y, return_inverse=True)
        if classes.shape[0] != 2:
            raise ValueError(
                f"TouchFilter is a binary classifier; y holds {classes.shape[0]} class(es): "
                f"{classes.tolist()!r}"
            )
        keras = _keras()
        with _quiet_tensorflow():
            self._fit_keras(keras, X, y_index, hidden, current(progress))
        self.classes_ = classes
        return self

    def _fit_keras(self, keras, X, y_index, hidden, progress: Progress | None) -> None:
        """Seed, split off the validation rows, build and train the Keras model."""
        if self.random_state is not None:
            import tensorflow as tf

            keras.utils.set_random_seed(int(self.random_state))
            tf.config.experimental.enable_op_determinism()
        X32 = X.astype(np.float32)
        y32 = y_index.astype(np.float32)
        validation = None
        if self.validation_fraction > 0:
            n_val = int(round(self.validation_fraction * X.shape[0]))
            if not 1 <= n_val < X.shape[0]:
                raise ValueError(
                    f"validation_fraction={self.validation_fraction} of {X.shape[0]} samples "
                    f"leaves no training or no validation rows"
                )
            order = np.random.default_rng(self.random_state).permutation(X.shape[0])
            held, kept = order[:n_val], order[n_val:]
            validation = (X32[held], y32[held])
            X32, y32 = X32[kept], y32[kept]
        model = self._build_model(X.shape[1], hidden)
        epochs = int(self.epochs)
        callbacks = []
        if progress is not None:  # watches the epochs, draws no random numbers
            callbacks.append(
                keras.callbacks.LambdaCallback(
                    on_epoch_end=lambda epoch, logs: progress(epoch + 1, epochs)
                )
            )
        history = model.fit(
            X32,
            y32,
            epochs=epochs,
            batch_size=int(self.batch_size),
            validation_data=validation,
            shuffle=True,
            verbose=self.verbose,
            callbacks=callbacks,
        )
        self.model_ = model
        self.history_ = {key: [float(v) for v in values] for key, values in history.history.items()}

    # ------------------------------------------------------------------ inference
    def predict_proba(self, X):
        """(n, 2) probabilities of classes_[0] (no touch) and classes_[1] (touch)."""
        check_is_fitted(self, "model_")
        X = validate_data(self, X, dtype=np.float64, reset=False).astype(np.float32)
        touch = np.empty(X.shape[0], dtype=np.float64)
        for start in range(0, X.shape[0], INFERENCE_BLOCK):
            block = X[start : start + INFERENCE_BLOCK]
            out = self.model_(block, training=False)
            touch[start : start + block.shape[0]] = np.asarray(out, dtype=np.float64)[:, 0]
        return np.column_stack([1.0 - touch, touch])

    def predict(self, X):
        """classes_[1] where p(touch) > 0.5, else classes_[0]."""
        proba = self.predict_proba(X)
        return self.classes_[(proba[:, 1] > 0.5).astype(np.intp)]

    # ------------------------------------------------------------------ persistence
    def save(self, path, metadata: dict[str, Any] | None = None) -> Path:
        """Write ``path`` (must end in ``.keras``) and its JSON sidecar; returns ``path``.

        Both files are written to temp names and renamed into place.
        """
        check_is_fitted(self, "model_")
        path = Path(path)
        if path.suffix != _KERAS_SUFFIX:
            raise ValueError(f"{path}: a touch filter file must end in {_KERAS_SUFFIX}")
        params = self.get_params(deep=False)
        params["hidden"] = [int(h) for h in params["hidden"]]
        header = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "class": f"{type(self).__module__}.{type(self).__qualname__}",
            "params": params,
            "classes": self.classes_.tolist(),
            "n_features_in": int(self.n_features_in_),
            "history": self.history_,
            "keras_version": _keras().__version__,
            "metadata": metadata or {},
        }
        save_keras_atomic(self.model_, path, header, sidecar_path(path))
        return path

    @classmethod
    def load(cls, path) -> TouchFilter:
        """Read a filter written by ``save``.

        Raises ``ModelFileError`` naming the file if the ``.keras`` file or its sidecar is
        missing, corrupt, of another format version, or if the two do not match.
        """
        path = Path(path)
        side = sidecar_path(path)
        if not path.is_file():
            raise ModelFileError(f"{path}: touch filter model file is missing")
        if not side.is_file():
            raise ModelFileError(f"{side}: touch filter sidecar is missing")
        try:
            header = json.loads(side.read_text(encoding="utf-8"))
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            raise ModelFileError(f"{side}: corrupt touch filter sidecar: {exc}") from exc
        check_header(header, side, FORMAT_NAME, FORMAT_VERSION, "touch filter")
        try:
            params = dict(header["params"])
            params["hidden"] = tuple(params["hidden"])
            estimator = cls(**params)
            hidden = estimator._check_params()
            classes = np.asarray(header["classes"])
            n_features = int(header["n_features_in"])
            history = {str(k): [float(v) for v in vals] for k, vals in header["history"].items()}
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ModelFileError(f"{side}: invalid touch filter sidecar: {exc}") from exc
        if classes.shape != (2,):
            raise ModelFileError(f"{side}: expected 2 classes, found {header['classes']!r}")
        model = load_keras_model(path, "touch filter model")
        widths = [layer.units for layer in model.layers if hasattr(layer, "units")]
        input_shape = tuple(model.inputs[0].shape) if model.inputs else ()
        if widths != [*hidden, 1] or input_shape[-1:] != (n_features,):
            raise ModelFileError(
                f"{path}: model layers {widths} with input {input_shape} do not match the "
                f"sidecar {side.name} (hidden {list(hidden)}, {n_features} features)"
            )
        estimator.model_ = model
        estimator.history_ = history
        estimator.classes_ = classes
        estimator.n_features_in_ = n_features
        return estimator
