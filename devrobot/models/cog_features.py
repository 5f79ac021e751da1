"""Features of Cog's hand learners (seed 002 ch. 4), pure functions of sensor traces.

Hardness (seed 002 §4.2.1, Figs. 4-5..4-7). One curl of one finger gives two numbers:

* ``Δt``: the duration of the non-constant phase of dp/dt (eq. 4.6), in units of one sensor
  sample (0.14 s). While the finger moves freely the potentiometer reading p(t) rises at a
  constant rate C1; once the object is firmly held dp/dt = 0. In between, the finger touches
  the object and its compliance lets the finger go on moving: the longer this lasts, the softer
  the object. Δt counts the samples from the first FSR contact until dp/dt reaches 0, over the
  closing part of the curl only (up to the first sample at its largest reading).
* the maximum force: the largest reading of the finger's FSRs over the curl as a 7-bit number
  (the 8-bit reading shifted right once, "to eliminate small noise").

Slip (seed 002 §4.2.2, eqs. 4.13, 4.15). The slip network sees f = 3 finger sensors at t = 2
time steps 0.28 s apart (2 samples of 0.14 s): 6 inputs, each a 7-bit reading quantized to 0..5
by the bins of eq. 4.15 (0 -> 0, 1-20 -> 1, 21-40 -> 2, 41-60 -> 3, 61-80 -> 4, 81-127 -> 5).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SAMPLE_S",
    "SLIP_STEP",
    "ZERO_TOLERANCE",
    "curl_features",
    "input_difference",
    "quantize",
    "seven_bit",
    "slip_inputs",
]

SAMPLE_S = 0.14  # s between two sensor samples of the 6811 (the unit of Δt)
SLIP_STEP = 2  # samples between the two time steps of the slip inputs (0.28 s)
ZERO_TOLERANCE = 0.25  # a dp/dt of at most this share of C1 is "zero": the stalled motor's
# creep (1-2 counts per sample while its PID duty and the cable tension rise) is not motion
_BIN_EDGES = np.array([1, 21, 41, 61, 81])  # eq. 4.15: lower edges of the bins 1..5


def seven_bit(reading8) -> np.ndarray:
    """8-bit readings (0..255) as 7-bit numbers (0..127): shifted right by one (seed §4.2.1)."""
    values = np.asarray(reading8)
    if values.size and (np.nanmin(values) < 0 or np.nanmax(values) > 255):
        raise ValueError(
            f"8-bit readings must be in 0..255, got {np.nanmin(values)}..{np.nanmax(values)}"
        )
    return np.right_shift(np.rint(values).astype(np.int64), 1)


def quantize(reading7) -> np.ndarray:
    """7-bit readings (0..127) to the levels 0..5 of eq. 4.15 (int64)."""
    values = np.asarray(reading7)
    if values.size and (np.min(values) < 0 or np.max(values) > 127):
        raise ValueError(
            f"7-bit readings must be in 0..127, got {np.min(values)}..{np.max(values)}"
        )
    return np.searchsorted(_BIN_EDGES, np.rint(values).astype(np.int64), side="right").astype(
        np.int64
    )


def curl_features(pot, force, *, zero_tolerance: float = ZERO_TOLERANCE) -> tuple[int, int]:
    """(Δt in samples of 0.14 s, maximum force 7-bit) of one curl (seed §4.2.1, eq. 4.6).

    `pot`: (T,) potentiometer readings of the finger's motor, one per 0.14 s sample, 0..255,
    increasing as the finger closes. `force`: (T,) or (T, k) 8-bit readings of the finger's FSRs.
    dp/dt is the difference of consecutive readings (counts per sample), over the closing part
    of the curl (up to its largest reading). C1 is the fastest rate the closing holds over 3
    samples (the median of 3); a difference is "zero" when at most `zero_tolerance` x C1 (at
    least 1 count). Δt counts the samples from the first FSR contact on while the finger still
    moves (dp/dt not zero), up to the first zero one: the finger stops when the object is firmly
    held. It is a count, not a span between "non-constant" samples, so the dip in dp/dt right
    after the proximal phalanx touches (the distal joint's spring preload lags the motor loop)
    and the PID's start-up (before any contact) do not change it; no contact gives Δt = 0.
    """
    pot = np.asarray(pot, dtype=float)
    force = np.asarray(force, dtype=float)
    if pot.ndim != 1 or len(pot) < 3:
        raise ValueError(f"pot must be a (T,) trace of at least 3 samples, got shape {pot.shape}")
    if force.shape[0] != len(pot):
        raise ValueError(f"force has {force.shape[0]} samples, pot {len(pot)}")
    max_force = int(seven_bit(force).max()) if force.size else 0
    closing = np.diff(pot[: int(np.argmax(pot)) + 1])
    if len(closing) == 0:
        return 0, max_force
    if len(closing) >= 3:  # C1 of eq. 4.6: the fastest rate held over 3 samples
        rate = float(np.max(np.median(np.lib.stride_tricks.sliding_window_view(closing, 3), 1)))
    else:
        rate = float(np.max(closing))
    felt = force.reshape(len(pot), -1).max(axis=1) > 0 if force.size else np.zeros(len(pot), bool)
    touched = np.flatnonzero(felt[: len(closing)])
    if rate <= 0 or len(touched) == 0:
        return 0, max_force
    # "the object and the finger are in contact, but the object's compliancy is letting the
    # finger continue to move" (seed 002 §4.2.1): the moving samples after the first contact
    moving = closing[int(touched[0]) :] > max(1.0, zero_tolerance * rate)
    return (int(np.argmin(moving)) if not moving.all() else len(moving)), max_force


def slip_inputs(sensors8, step: int = SLIP_STEP) -> np.ndarray:
    """(T - step, 2 f) inputs of the slip network from (T, f) 8-bit finger readings.

    Row k holds the quantized 7-bit readings (eq. 4.15) at sample k and at sample k + step
    (0.28 s later for step 2): [q(s_1(k)) .. q(s_f(k)), q(s_1(k+step)) .. q(s_f(k+step))]."""
    sensors8 = np.asarray(sensors8)
    if sensors8.ndim != 2:
        raise ValueError(f"sensors must be (T, f), got shape {sensors8.shape}")
    if step < 1:
        raise ValueError(f"step must be >= 1 sample, got {step}")
    q = quantize(seven_bit(sensors8))
    if len(q) <= step:
        return np.zeros((0, 2 * q.shape[1]), dtype=np.int64)
    return np.concatenate([q[:-step], q[step:]], axis=1)


def input_difference(inputs) -> np.ndarray:
    """Table 4.2's "input difference": per row of `slip_inputs`, the later minus the earlier
    level of the sensor whose level changed most (ties: the first such sensor)."""
    inputs = np.asarray(inputs)
    f = inputs.shape[1] // 2
    change = inputs[:, f:] - inputs[:, :f]
    which = np.argmax(np.abs(change), axis=1)
    return change[np.arange(len(change)), which]
