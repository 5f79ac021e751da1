"""Cog's learners on recorded data (seed 002 ch. 4): features from cog dataset frames, the
hardness network, the slip networks and their learning-rate sweep, and the RPN grasp loop.

Frames are the rows of a cog dataset (`devrobot dataset build --kind cog`): one row per sensor
sample every 0.14 s with `trial`, `kind`, `object`, `compliance`, `time`, `finger`,
`pot:<motor>`, `fsr:<sensor>` (8-bit counts), `slip`. A finger's FSRs are the `fsr:<finger>_*`
columns; the slip network's three finger sensors are, per finger, the largest of them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from devrobot.models.backprop import MomentumMLP
from devrobot.models.cog_features import (
    SLIP_STEP,
    curl_features,
    input_difference,
    slip_inputs,
)
from devrobot.models.competitive import CompetitiveNet
from devrobot.models.rpn import ClassifiedRPN, reward_from_slip

FINGERS = ("index", "middle", "ring")
HOLD_FROM_S = 1.5  # s into a slip or grasp trial: the support lets go and the grip alone holds
# the object (`devrobot.cog_trials.RELEASE_S`). The slip network's rows start here, in training
# as in a grasp's S(x): the thesis' inputs are "taken ... as the fingers curled around" the cup,
# and the fingers closing on the held object before it are neither slip nor hold. Rows of zero
# readings then mean the object has gone from the fingers -- a drop, which is a slip.


# --- hardness ---------------------------------------------------------------------------------
def _fsr_columns(columns: Sequence[str], finger: str, where: str) -> list[str]:
    cols = [c for c in columns if c.startswith(f"fsr:{finger}_")]
    if not cols:
        raise ValueError(f"{where}: no fsr:{finger}_* column for finger {finger!r}")
    return cols


def hardness_features(frame: pd.DataFrame, where: str = "dataset") -> pd.DataFrame:
    """One row per hardness trial: trial, object, compliance, dt (samples of 0.14 s), force
    (7-bit), the features of `devrobot.models.cog_features.curl_features`."""
    rows = []
    curls = frame[frame["kind"] == "hardness"]
    if curls.empty:
        raise ValueError(f"{where}: no hardness trials")
    for trial, g in curls.groupby("trial", sort=True):
        g = g.sort_values("time")
        finger = str(g["finger"].iloc[0])
        pot = f"pot:{finger}"
        if pot not in g.columns:
            raise ValueError(f"{where}: trial {trial}: no column {pot} for finger {finger!r}")
        dt, force = curl_features(
            g[pot].to_numpy(), g[_fsr_columns(g.columns, finger, where)].to_numpy()
        )
        rows.append({"trial": int(trial), "object": str(g["object"].iloc[0]),
                     "compliance": int(g["compliance"].iloc[0]), "finger": finger,
                     "dt": dt, "force": force})  # fmt: skip
    return pd.DataFrame(rows)


def fit_hardness(train: pd.DataFrame, settings, seed: int, epochs: int | None = None,
                 init: str = "samples") -> CompetitiveNet:  # fmt: skip
    """The competitive net on the training curls' (dt, force); neurons get classes from the
    training rows only."""
    s = settings
    net = CompetitiveNet(
        n_neurons=s.n_neurons, epochs=epochs or s.epochs, learning_rate=s.learning_rate,
        learning_rate_end=s.learning_rate_end, beta=s.beta, radius=s.radius,
        width_start=s.width_start, width_end=s.width_end, init=init, random_state=seed,
        history_epochs=tuple(e for e in (0, 5, 20, 100, 500) if e <= (epochs or s.epochs)),
    )  # fmt: skip
    X = train[["dt", "force"]].to_numpy(dtype=float)
    net.fit(X)
    net.assign_classes(X, train["compliance"].to_numpy())
    return net


def nearest_neighbour(train_X, train_y, test_X) -> np.ndarray:
    """1-NN labels, features scaled by the training range."""
    train_X = np.asarray(train_X, dtype=float)
    test_X = np.asarray(test_X, dtype=float)
    low = train_X.min(axis=0)
    span = np.where(np.ptp(train_X, axis=0) > 0, np.ptp(train_X, axis=0), 1.0)
    a, b = (train_X - low) / span, (test_X - low) / span
    d = ((b[:, None, :] - a[None, :, :]) ** 2).sum(axis=-1)
    return np.asarray(train_y)[np.argmin(d, axis=1)]


def majority(labels) -> int:
    values, counts = np.unique(np.asarray(labels), return_counts=True)
    return int(values[np.argmax(counts)])


# --- slip -------------------------------------------------------------------------------------
def finger_readings(columns, fingers: Sequence[str] = FINGERS) -> np.ndarray:
    """(T, 3) 8-bit readings: per finger the largest of its FSRs. `columns`: a frame or a dict
    of (T,) arrays (a `CogTrace.columns`)."""
    names = list(columns.keys()) if isinstance(columns, dict) else list(columns.columns)
    out = []
    for finger in fingers:
        cols = _fsr_columns(names, finger, "slip inputs")
        out.append(np.max(np.stack([np.asarray(columns[c]) for c in cols], axis=1), axis=1))
    return np.stack(out, axis=1)


def slip_labels(slip, step: int = SLIP_STEP) -> np.ndarray:
    """Row k of `slip_inputs` is a slip when the object slipped at a sample k+1 .. k+step."""
    slip = np.asarray(slip, dtype=bool)
    if len(slip) <= step:
        return np.zeros(0, dtype=bool)
    windows = np.stack([slip[j : len(slip) - step + j] for j in range(1, step + 1)], axis=1)
    return windows.any(axis=1)


@dataclass
class SlipRows:
    """The slip network's rows: inputs (n, 6) levels 0..5, labels (n,), trial (n,)."""

    X: np.ndarray
    y: np.ndarray
    trial: np.ndarray

    def take(self, trials) -> SlipRows:
        keep = np.isin(self.trial, np.asarray(list(trials)))
        return SlipRows(self.X[keep], self.y[keep], self.trial[keep])


def slip_rows(frame: pd.DataFrame, where: str = "dataset",
              hold_from_s: float | None = HOLD_FROM_S) -> SlipRows:  # fmt: skip
    """The slip trials' input rows (`slip_inputs`), labels (`slip_labels`) and trial ids; with
    `hold_from_s` (s) only the rows whose first sample is at or after it (the held phase)."""
    xs, ys, ts = [], [], []
    slips = frame[frame["kind"] == "slip"]
    if slips.empty:
        raise ValueError(f"{where}: no slip trials")
    for trial, g in slips.groupby("trial", sort=True):
        g = g.sort_values("time")
        X = slip_inputs(finger_readings(g))
        y = slip_labels(g["slip"].to_numpy())
        if hold_from_s is not None:
            keep = g["time"].to_numpy(dtype=float)[: len(X)] >= hold_from_s - 1e-9
            X, y = X[keep], y[keep]
        xs.append(X)
        ys.append(y)
        ts.append(np.full(len(X), int(trial)))
    return SlipRows(np.concatenate(xs), np.concatenate(ys).astype(float), np.concatenate(ts))


def split_trials(trials, val_share: float, test_share: float, rng: np.random.Generator):
    """Whole trials to (train, val, test) id arrays (at least one trial each when >= 3)."""
    ids = np.array(sorted(set(int(t) for t in trials)))
    if len(ids) < 3:
        raise ValueError(f"the slip split needs at least 3 trials, got {len(ids)}")
    ids = ids[rng.permutation(len(ids))]
    n_test = max(1, round(test_share * len(ids)))
    n_val = max(1, round(val_share * len(ids)))
    return ids[n_test + n_val :], ids[n_test : n_test + n_val], ids[:n_test]


def unique_patterns(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Distinct input rows with their majority label (eq. 4.13: the net learns patterns) and
    the number of patterns seen with both labels."""
    patterns, inverse = np.unique(X, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    share = np.bincount(inverse, weights=y, minlength=len(patterns)) / np.bincount(inverse)
    conflicting = int(np.sum((share > 0) & (share < 1)))
    return patterns.astype(float), (share >= 0.5).astype(float), conflicting


def slip_sweep(train: SlipRows, val: SlipRows, settings, seed: int, progress=None) -> list[dict]:
    """Every (second hidden layer, learning rate) net trained on the training patterns; each
    entry has its validation error (mean ½ e² over the validation rows) and its history."""
    s = settings
    X, y, _ = unique_patterns(train.X, train.y)
    out = []
    for second in s.second_hidden:
        for eta in s.learning_rates:
            net = MomentumMLP(hidden=(s.first_hidden, second), learning_rate=eta,
                              momentum=s.momentum, epochs=s.epochs, target_sse=s.target_sse,
                              random_state=seed)  # fmt: skip
            net.fit(X, y)
            err = float(0.5 * np.mean((val.y - net.predict_proba(val.X)) ** 2))
            out.append({"second_hidden": second, "learning_rate": eta, "val_error": err,
                        "val_accuracy": float(np.mean(net.predict(val.X) == val.y)),
                        "epochs": net.epochs_run_, "converged": bool(net.converged_),
                        "history": [float(v) for v in net.history_], "net": net})  # fmt: skip
            if progress:
                progress(f"slip net 6-{second}: eta {eta:g}, {net.epochs_run_} epochs, "
                         f"SSE {net.history_[-1]:.4f}, validation error {err:.4f}")  # fmt: skip
    return out


def table_4_2(net: MomentumMLP, rows: SlipRows) -> list[dict]:
    """Per input difference (-5..5): rows, share slipped, mean network output."""
    out = []
    if not len(rows.X):
        return out
    diff = input_difference(rows.X)
    output = net.predict_proba(rows.X)
    for value in range(5, -6, -1):
        sel = diff == value
        if sel.any():
            out.append({"input_difference": value, "rows": int(sel.sum()),
                        "slipped_share": float(rows.y[sel].mean()),
                        "slipped": bool(rows.y[sel].mean() >= 0.5),
                        "output": float(output[sel].mean())})  # fmt: skip
    return out


def slip_output(net: MomentumMLP | None, columns: dict, slip=None, time=None,
                start_s: float | None = None) -> float:  # fmt: skip
    """S(x) of a grasp: the largest slip-network output over the trace's input rows (with no
    network: 1 if the ground truth saw a slip, else 0). With `time` ((T,) s) and `start_s` (s):
    only the rows whose first sample is at or after `start_s` -- the hold test, from the moment
    the support lets go: the fingers closing on the object before it are not a slip."""
    keep = None
    if time is not None and start_s is not None:
        keep = np.asarray(time, dtype=float) >= float(start_s) - 1e-9
    if net is None:
        slip = np.asarray(slip, dtype=bool)
        return float(np.any(slip if keep is None else slip[keep]))
    X = slip_inputs(finger_readings(columns))
    if keep is not None:
        X = X[keep[: len(X)]]
    return float(np.max(net.predict_proba(X))) if len(X) else 0.0


# --- grasp ------------------------------------------------------------------------------------
GraspFn = Callable[[str, int, int], object]  # (object, action, seed) -> CogTrace


def grasp_outcome(trace, slip_net) -> dict:
    """S(x), r and the ground truth of one grasp; `success` = stable and not crushed."""
    hold = (trace.info or {}).get("hold_from_s", HOLD_FROM_S)
    s = slip_output(slip_net, trace.columns, trace.slip, trace.time, hold)
    return {"slip_output": s, "reward": reward_from_slip(min(max(s, 0.0), 1.0)),
            "stable": bool(trace.stable), "crushed": bool(trace.crushed),
            "success": bool(trace.stable) and not bool(trace.crushed)}  # fmt: skip


def learn_class(h: int, objects: Sequence[str], grasp: GraspFn, slip_net, settings,
                n_classes: int, n_actions: int, seed: int, grasp_seed: int) -> dict:  # fmt: skip
    """The RPN loop of one hardness class with `grasp` in the loop, then the test trials
    (the learned choice: among the actions of the best merit, within `test_margin`; seeds the
    learning never used)."""
    rng = np.random.default_rng([seed, h])
    rpn = ClassifiedRPN(n_classes, n_actions, settings.learning_rate, settings.damping)
    trials = []

    def act(action: int, t: int) -> float:
        obj = objects[t % len(objects)]
        outcome = grasp_outcome(grasp(obj, action, grasp_seed + 1000 * h + t), slip_net)
        trials.append({"object": obj, "action": action, **outcome})
        return outcome["reward"]

    run = rpn.learn(h, settings.learning_trials, act, rng)
    tests = []
    for t in range(settings.test_trials):
        action = rpn.choose_learned(h, rng, settings.test_margin)
        obj = objects[t % len(objects)]
        outcome = grasp_outcome(grasp(obj, action, grasp_seed + 1000 * h + 500 + t), slip_net)
        tests.append({"object": obj, "action": action, **outcome})
    return {"class": h, "objects": list(objects), "learning": trials,
            "weights": run["weights"].tolist(), "probabilities": rpn.probabilities(h).tolist(),
            "test": tests,
            "success": float(np.mean([t["success"] for t in tests]))}  # fmt: skip


def replay_runs(table: dict[int, list[float]], pairs, steps: int, n_actions: int,
                seed: int) -> list[dict]:  # fmt: skip
    """RPN runs of one class on recorded rewards: each step draws one recorded grasp of the
    chosen action (`table`: action -> rewards); per (ξ, η) pair the weights over the steps."""
    out = []
    for k, (xi, eta) in enumerate(pairs):
        rng = np.random.default_rng([seed, k])
        rpn = ClassifiedRPN(1, n_actions, eta, xi)
        run = rpn.learn(0, steps, lambda a, t, rng=rng: float(rng.choice(table[a])), rng)
        out.append({"damping": xi, "learning_rate": eta, "weights": run["weights"].tolist(),
                    "final_probabilities": rpn.probabilities(0).tolist(),
                    "best_action": rpn.best(0)})  # fmt: skip
    return out
