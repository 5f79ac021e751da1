"""Several ECS CNNs trained at once in one TensorFlow graph: the folds of a cross-validation.

Why: the seed-003 protocol (batch 12, Adam 0.001, 15 epochs) makes 250,000 optimizer steps for
5 folds on 50,000 frames, and on two CPU cores a step of this tiny network (2,985 parameters)
costs TensorFlow's per-op dispatch, not arithmetic (benchmarks/README.md: ~4 ms per step with
Keras, 64 steps per compiled call). The folds of a cross-validation are independent, so
``train_stack`` trains F of them side by side: one step updates all F networks with the same
number of ops, each on its own batch of 12 of its own training frames. The networks do not
interact (each fold's loss depends only on its own weights; Adam is elementwise), so a fold's
weights are the same whether it is trained alone or stacked with others (asserted in the tests
to float32 rounding).

Per fold f the network is exactly ``devrobot.models.ecs.build_cnn``'s (valid 3x3 convs with 8
and 16 filters, ReLU, 2x2 max-pools, flatten, dropout 0.5, dense softmax over 9) and the
training is Keras' ``fit`` protocol: per epoch a new shuffle of the fold's training frames,
batches of 12 in that order (the last one partial), the mean categorical cross-entropy of the
batch, Adam (lr 0.001, beta 0.9 / 0.999, epsilon 1e-7, Keras' bias-corrected form), inputs
standardized per cell with the fold's training mean and standard deviation. Stacked, the F
networks are one graph: fold f's frames are channel f of a (12, 15, W, F) batch, conv1 is a
depthwise conv (8 filters per channel), conv2 a grouped conv (F groups of 8 -> 16), the dense
layer a batched matmul. Folds of different sizes make different numbers of steps per epoch: a
fold past its last batch is masked (no update, no Adam step).

Determinism: initial weights (Glorot uniform, zero biases, as Keras), shuffles and dropout
masks come from ``seeds[f]`` alone (numpy ``SeedSequence`` children and TensorFlow stateless
random ops), so the same seeds give the same networks. The loss uses log-softmax of the logits
(Keras clips the softmax output at 1e-7 instead; the same value and gradient elsewhere).

One host round trip per epoch: the epoch's batch indices go in, a ``tf.while_loop`` runs every
step in the graph.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from devrobot.data.ecs_features import ECS_CLASSES, N_SECTIONS
from devrobot.models.ecs import CONV_FILTERS, DROPOUT, KERNEL, POOL, check_frames

__all__ = ["StackResult", "glorot_weights", "train_stack"]

N_CLASSES = len(ECS_CLASSES)
BETA_1, BETA_2, EPSILON = 0.9, 0.999, 1e-7  # Keras' Adam defaults


@dataclass
class StackResult:
    """Per fold: ``weights[f]`` (the ``NumpyCNN`` dict: kernels, biases, mean, scale, float64),
    ``history[f]`` ({"loss": per-epoch mean training loss}), ``steps[f]`` optimizer steps."""

    weights: list[dict[str, np.ndarray]]
    history: list[dict[str, list[float]]]
    steps: list[int]


def _flat_size(width: int) -> int:
    h = ((N_SECTIONS - KERNEL + 1) // POOL - KERNEL + 1) // POOL
    w = ((width - KERNEL + 1) // POOL - KERNEL + 1) // POOL
    return h * w * CONV_FILTERS[1]


def glorot_weights(width: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Initial weights of one network as Keras draws them: Glorot uniform kernels
    (limit sqrt(6 / (fan_in + fan_out)), conv fans = 9 x channels), zero biases; float32."""
    c1, c2 = CONV_FILTERS
    k = KERNEL * KERNEL

    def glorot(shape, fan_in, fan_out):
        limit = math.sqrt(6.0 / (fan_in + fan_out))
        return rng.uniform(-limit, limit, size=shape).astype(np.float32)

    flat = _flat_size(width)
    return {
        "conv1_kernel": glorot((KERNEL, KERNEL, 1, c1), k * 1, k * c1),
        "conv1_bias": np.zeros(c1, np.float32),
        "conv2_kernel": glorot((KERNEL, KERNEL, c1, c2), k * c1, k * c2),
        "conv2_bias": np.zeros(c2, np.float32),
        "dense_kernel": glorot((flat, N_CLASSES), flat, N_CLASSES),
        "dense_bias": np.zeros(N_CLASSES, np.float32),
    }


def _epoch_batches(rng: np.random.Generator, n: int, batch: int) -> np.ndarray:
    """(steps, batch) positions 0..n-1 of one shuffled epoch, -1 padding the last batch."""
    order = rng.permutation(n)
    steps = math.ceil(n / batch)
    out = np.full(steps * batch, -1, dtype=np.int64)
    out[:n] = order
    return out.reshape(steps, batch)


class _Graph:
    """The stacked networks as TensorFlow variables and the compiled epoch function."""

    def __init__(self, tf, init: list[dict[str, np.ndarray]], width: int, lr: float) -> None:
        self.tf = tf
        folds = len(init)
        self.folds, self.width = folds, width
        c1, c2 = CONV_FILTERS
        self.params = [tf.Variable(a, dtype=tf.float32) for a in self.stacked(init)]
        self.m = [tf.Variable(tf.zeros_like(p)) for p in self.params]
        self.v = [tf.Variable(tf.zeros_like(p)) for p in self.params]
        self.t = tf.Variable(tf.zeros(folds, tf.float32))  # Adam steps per fold
        self.lr = float(lr)
        # per-variable broadcast of a per-fold (F,) vector
        self.spread = [
            lambda a: tf.reshape(a, (1, 1, folds, 1)),
            lambda a: tf.repeat(a, c1),
            lambda a: tf.reshape(tf.repeat(a, c2), (1, 1, 1, folds * c2)),
            lambda a: tf.repeat(a, c2),
            lambda a: tf.reshape(a, (folds, 1, 1)),
            lambda a: tf.reshape(a, (folds, 1)),
        ]
        self.epoch = tf.function(self._epoch, reduce_retracing=True)

    @staticmethod
    def stacked(init: list[dict[str, np.ndarray]]) -> list[np.ndarray]:
        """The F networks' weights in the stacked layouts: conv1 (3, 3, F, 8) depthwise;
        conv2 (3, 3, 8, 16 F) grouped, fold-major output blocks; dense (F, flat, 9)."""
        return [
            np.concatenate([w["conv1_kernel"] for w in init], axis=2),
            np.concatenate([w["conv1_bias"] for w in init]),
            np.concatenate([w["conv2_kernel"] for w in init], axis=3),
            np.concatenate([w["conv2_bias"] for w in init]),
            np.stack([w["dense_kernel"] for w in init]),
            np.stack([w["dense_bias"] for w in init]),
        ]

    def logits(self, x, keep=None):
        """x (B, 15, W, F) standardized -> (F, B, 9) logits; `keep` (F, B, flat) dropout mask."""
        tf = self.tf
        k1, b1, k2, b2, kd, bd = self.params
        c1, c2 = CONV_FILTERS
        a = tf.nn.relu(tf.nn.depthwise_conv2d(x, k1, [1, 1, 1, 1], "VALID") + b1)
        a = tf.nn.max_pool2d(a, POOL, POOL, "VALID")
        a = tf.nn.relu(tf.nn.conv2d(a, k2, 1, "VALID") + b2)  # F groups of 8 -> 16
        a = tf.nn.max_pool2d(a, POOL, POOL, "VALID")
        batch, h, w = tf.shape(a)[0], a.shape[1], a.shape[2]
        a = tf.reshape(a, (batch, h, w, self.folds, c2))
        a = tf.reshape(tf.transpose(a, (3, 0, 1, 2, 4)), (self.folds, batch, h * w * c2))
        if keep is not None:  # inverted dropout: kept units x 1 / (1 - rate)
            a = a * keep / (1.0 - DROPOUT)
        return tf.einsum("fbi,fic->fbc", a, kd) + bd[:, None, :]

    def _inputs(self, frames, mean, inv_scale, idx):
        """idx (F, B) rows of `frames` -> (B, 15, W, F) standardized per fold."""
        tf = self.tf
        x = tf.gather(frames, tf.maximum(idx, 0))  # (F, B, 15, W)
        x = (x - mean[:, None]) * inv_scale[:, None]
        return tf.transpose(x, (1, 2, 3, 0))

    def _epoch(self, frames, labels_all, mean, inv_scale, batches, seeds, epoch):
        """One epoch: batches (S, F, B) frame rows (-1 padding); returns (F,) summed loss and
        (F,) frame counts."""
        tf = self.tf
        folds = self.folds
        flat = int(self.params[4].shape[1])
        steps = tf.shape(batches)[0]
        batch = tf.shape(batches)[2]

        def body(s, loss_sum, count):
            idx = batches[s]  # (F, B)
            weight = tf.cast(idx >= 0, tf.float32)
            n = tf.reduce_sum(weight, axis=1)  # (F,)
            active = tf.cast(n > 0, tf.float32)
            x = self._inputs(frames, mean, inv_scale, idx)
            labels = tf.gather(labels_all, tf.maximum(idx, 0))  # (F, B)
            counter = epoch * 1_000_003 + tf.cast(s, tf.int64)  # one dropout draw per step
            keep = tf.stack([
                tf.cast(tf.random.stateless_uniform(
                    (batch, flat), tf.stack([seeds[f], counter])) >= DROPOUT, tf.float32)
                for f in range(folds)
            ])  # fmt: skip
            with tf.GradientTape() as tape:
                logp = tf.nn.log_softmax(self.logits(x, keep))
                picked = tf.gather(logp, labels, axis=2, batch_dims=2)
                per_fold = -tf.reduce_sum(picked * weight, axis=1) / tf.maximum(n, 1.0)
                total = tf.reduce_sum(per_fold)
            grads = tape.gradient(total, self.params)
            self.t.assign_add(active)
            t = tf.maximum(self.t, 1.0)
            # Adam (Keras): alpha = lr sqrt(1 - b2^t) / (1 - b1^t); m, v moving moments
            alpha = self.lr * tf.sqrt(1.0 - BETA_2**t) / (1.0 - BETA_1**t)
            for p, m, v, g, spread in zip(self.params, self.m, self.v, grads, self.spread):
                on = spread(active)
                m.assign(m + on * (g - m) * (1.0 - BETA_1))
                v.assign(v + on * (g * g - v) * (1.0 - BETA_2))
                p.assign_sub(on * spread(alpha) * m / (tf.sqrt(v) + EPSILON))
            return s + 1, loss_sum + per_fold * n, count + n

        zeros = tf.zeros(folds, tf.float32)
        _, loss_sum, count = tf.while_loop(
            lambda s, *_: s < steps, body, (tf.constant(0), zeros, zeros)
        )
        return loss_sum, count

    def weights(self) -> list[dict[str, np.ndarray]]:
        c1, c2 = CONV_FILTERS
        k1, b1, k2, b2, kd, bd = (p.numpy().astype(np.float64) for p in self.params)
        return [
            {
                "conv1_kernel": k1[:, :, f : f + 1, :],
                "conv1_bias": b1[f * c1 : (f + 1) * c1],
                "conv2_kernel": k2[..., f * c2 : (f + 1) * c2],
                "conv2_bias": b2[f * c2 : (f + 1) * c2],
                "dense_kernel": kd[f],
                "dense_bias": bd[f],
            }
            for f in range(self.folds)
        ]


_GRAPHS: dict[tuple[int, int, float], _Graph] = {}


def _graph(tf, init: list[dict[str, np.ndarray]], width: int, lr: float) -> _Graph:
    """A graph for len(init) networks of width `width`, reset to `init`: one per shape in a
    process, so that its epoch function is traced once (tracing costs seconds)."""
    key = (len(init), width, float(lr))
    graph = _GRAPHS.get(key)
    if graph is None:
        graph = _GRAPHS[key] = _Graph(tf, init, width, lr)
        return graph
    fresh = _Graph.stacked(init)
    for p, m, v, value in zip(graph.params, graph.m, graph.v, fresh):
        p.assign(value)
        m.assign(tf.zeros_like(m))
        v.assign(tf.zeros_like(v))
    graph.t.assign(tf.zeros_like(graph.t))
    return graph


def train_stack(
    frames,
    labels,
    train_sets: Sequence[np.ndarray],
    seeds: Sequence[int],
    *,
    epochs: int = 15,
    batch_size: int = 12,
    learning_rate: float = 1e-3,
    progress: Callable[[int, int], None] | None = None,
) -> StackResult:
    """Train one CNN per entry of `train_sets` (row indices into `frames` (n, 15, W) and
    `labels` (n,) class indices) with its seed, all at once; see the module docstring.

    ``progress(done, epochs)`` after each epoch. Returns per-fold NumpyCNN weights (with the
    fold's standardization) and loss histories.
    """
    from devrobot.models.touch_filter import _keras, _quiet_tensorflow

    frames = check_frames(frames)
    labels = np.asarray(labels, dtype=np.int64)
    if labels.shape != (frames.shape[0],):
        raise ValueError(f"labels have shape {labels.shape}; expected ({frames.shape[0]},)")
    if labels.size and (labels.min() < 0 or labels.max() >= N_CLASSES):
        raise ValueError(f"labels must be class indices 0..{N_CLASSES - 1}")
    if len(train_sets) != len(seeds) or not train_sets:
        raise ValueError(f"{len(train_sets)} training sets for {len(seeds)} seeds")
    for name, value in (("epochs", epochs), ("batch_size", batch_size)):
        if not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    sets = [np.asarray(t, dtype=np.int64) for t in train_sets]
    for k, rows in enumerate(sets):
        if rows.size == 0 or rows.min() < 0 or rows.max() >= frames.shape[0]:
            raise ValueError(f"training set {k} is empty or indexes outside the frames")
    width = frames.shape[2]
    folds = len(sets)
    # per fold: children of its seed for the weights, the shuffles and the dropout masks
    children = [np.random.SeedSequence(int(s)).spawn(3) for s in seeds]
    init = [glorot_weights(width, np.random.default_rng(c[0])) for c in children]
    shufflers = [np.random.default_rng(c[1]) for c in children]
    drop_seeds = [int(c[2].generate_state(1, np.uint32)[0] >> 1) for c in children]
    means, scales = [], []
    for rows in sets:
        x = frames[rows]
        mean, scale = x.mean(axis=0), x.std(axis=0)
        means.append(mean)
        scales.append(np.where(scale > 1e-12, scale, 1.0))
    _keras()  # TensorFlow imported quietly
    import tensorflow as tf

    with _quiet_tensorflow():
        graph = _graph(tf, init, width, learning_rate)
        labels_t = tf.constant(labels, tf.int64)
        data = tf.constant(frames.astype(np.float32))
        mean_t = tf.constant(np.stack(means).astype(np.float32))
        inv_t = tf.constant((1.0 / np.stack(scales)).astype(np.float32))
        seeds_t = tf.constant(drop_seeds, tf.int64)
        history: list[dict[str, list[float]]] = [{"loss": []} for _ in range(folds)]
        for epoch in range(epochs):
            per_fold = [_epoch_batches(rng, rows.size, batch_size) for rng, rows in
                        zip(shufflers, sets)]  # fmt: skip
            steps = max(b.shape[0] for b in per_fold)
            batches = np.full((steps, folds, batch_size), -1, dtype=np.int64)
            for f, (b, rows) in enumerate(zip(per_fold, sets)):
                batches[: b.shape[0], f] = np.where(b >= 0, rows[np.maximum(b, 0)], -1)
            loss_sum, count = graph.epoch(data, labels_t, mean_t, inv_t, tf.constant(batches),
                                          seeds_t, tf.constant(epoch, tf.int64))  # fmt: skip
            for f in range(folds):
                history[f]["loss"].append(float(loss_sum[f] / max(float(count[f]), 1.0)))
            if progress is not None:
                progress(epoch + 1, epochs)
        weights = graph.weights()
    for f in range(folds):
        weights[f]["mean"] = means[f]
        weights[f]["scale"] = scales[f]
    steps = [int(epochs * math.ceil(rows.size / batch_size)) for rows in sets]
    return StackResult(weights=weights, history=history, steps=steps)
