"""GTac signal processing (Algorithm 1) and the sectionwise features (SWF) of seed 003.

Pure numpy, no pybullet: everything here works on the arrays of one recording, vectorized over
all its frames (no Python loop over frames).

Frame contract (what an ECS recording delivers, one row per 150 Hz frame)
---------------------------------------------------------------------------
- ``raw``: (n, 285) raw counts, or the same as (n, 15, 19). 15 sensor units (sections), each
  19 values: 16 FA-I taxel counts of its 4x4 grid (2.5 mm pitch) in row-major order
  (index = 4 * (r - 1) + (c - 1), rows r and columns c numbered 1..4 as in eq. 3), then the
  3 SA-II counts (x shear, y shear, z normal) in the section frame. Section k of the 15 is
  finger f = k // 3 (0 thumb, 1 index, 2 middle, 3 ring, 4 little) and section s = k % 3
  (0 distal, 1 middle, 2 proximal); the paper labels the same unit GTac# = f * 4 + s
  (``gtac_number``), so the 15 rows are the paper's units in increasing GTac# order.
- per frame: a class label (one of ``ECS_CLASSES``, or its index), the id of the stimulus trial
  the frame belongs to, and the id of the recording. Frames of one recording are consecutive
  in time: eq. 5's differences and the moving average run along the frame axis.

Algorithm 1 (``algorithm1``)
----------------------------
The first ``L1 = 300`` frames initialize: the baseline X̄ is the mean of their last third (100
frames, 0.67 s). The main loop runs on the frames after them: ĝ = g_raw - X̄; g̃ is the mean of
the last 6 ĝ (the moving-average buffer starts filled with zeros, so its first 5 outputs divide
by 6 as the pseudocode's Σ g⁶ / 6 does); a section is in contact when |Σ R̃| >= T1 (eq. 1) or
|ΔB̃| >= T2 (eq. 2), and its SA-II values are set to 0 while it is not. The paper gives no
values for T1 / T2 ("established by trial and error"): ``DEFAULT_T1`` / ``DEFAULT_T2`` are this
project's, in the same raw counts.

Sectionwise features (``sectionwise_features``), per section and frame, eqs. 3-5
--------------------------------------------------------------------------------
Feature channels of the 15 x 33 frame (``FEATURE_NAMES``): 0-15 R (filtered taxels), 16-18
ΔB^{x,y,z}, 19-20 x_e, y_e (mm, eq. 3, divided by 16 as printed, not by SR), 21 SR (eq. 4),
22 dFA (eq. 5), 23-25 SFA^{x,y,z} = ΔB / SR (eq. 4; 0 where |SR| < ``SR_MIN``, which the paper
does not say how it handles), 26-28 dSA^{x,y,z} (eq. 5), 29-32 the tactile events of the FA-I
layer and of the SA-II x, y, z axes: sign(d) where |d| > 20 (the paper's |F| = |S^i| = 20),
else 0, so an event also says its direction. The first frame of a recording has no previous
frame: its dFA / dSA (and events) are 0. Without SWF the frame is the first 19 channels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BASELINE_SAMPLES",
    "DEFAULT_T1",
    "DEFAULT_T2",
    "ECS_CLASSES",
    "EVENT_THRESHOLD",
    "FEATURE_NAMES",
    "FRAME_RATE_HZ",
    "MOVING_AVERAGE",
    "N_FEATURES",
    "N_RAW",
    "N_SECTIONS",
    "N_SWF",
    "RAW_PER_FRAME",
    "SR_MIN",
    "SWF_SLICE",
    "TAXEL_PITCH_MM",
    "ECSFeatures",
    "LiveFeatures",
    "algorithm1",
    "as_sections",
    "class_indices",
    "filter_signals",
    "gtac_number",
    "initial_baseline",
    "recording_features",
    "sectionwise_features",
]

N_FINGERS = 5
SECTIONS_PER_FINGER = 3
N_SECTIONS = N_FINGERS * SECTIONS_PER_FINGER  # 15 GTac units
N_TAXELS = 16  # FA-I 4x4 grid, row-major
GRID = 4
N_SA = 3  # SA-II x, y shear, z normal
N_RAW = N_TAXELS + N_SA  # 19 signals per section
RAW_PER_FRAME = N_SECTIONS * N_RAW  # 285
N_SWF = 14
N_FEATURES = N_RAW + N_SWF  # 33
SWF_SLICE = slice(N_RAW, N_FEATURES)  # channels 19-32: the SWF alone
FRAME_RATE_HZ = 150.0
BASELINE_SAMPLES = 300  # L1
MOVING_AVERAGE = 6
TAXEL_PITCH_MM = 2.5  # e of eq. 3
EVENT_THRESHOLD = 20.0  # |F| = |S^i| = 20 counts per frame
DEFAULT_T1 = 60.0  # counts, summed FA-I (eq. 1); this project's choice
DEFAULT_T2 = 25.0  # counts, SA-II magnitude (eq. 2); this project's choice
SR_MIN = 1.0  # counts: below this |SR|, SFA = ΔB / SR is set to 0

ECS_CLASSES: tuple[str, ...] = (
    "forward", "backward", "left", "right", "none", "pull", "push", "twist_cw", "twist_ccw",
)  # fmt: skip
"""The 9 extrinsic contact states in the paper's order; a label is an index into this."""

FEATURE_NAMES: tuple[str, ...] = (
    *(f"R{r}{c}" for r in range(1, GRID + 1) for c in range(1, GRID + 1)),
    "dBx", "dBy", "dBz", "x_e", "y_e", "SR", "dFA", "SFAx", "SFAy", "SFAz",
    "dSAx", "dSAy", "dSAz", "event_FA", "event_SAx", "event_SAy", "event_SAz",
)  # fmt: skip


def gtac_number(section: int) -> int:
    """The paper's GTac# (f * 4 + s) of row `section` (0..14, f = section // 3, s = section % 3)."""
    if not 0 <= section < N_SECTIONS:
        raise ValueError(f"section must be in 0..{N_SECTIONS - 1}, got {section}")
    return (section // SECTIONS_PER_FINGER) * 4 + section % SECTIONS_PER_FINGER


def class_indices(labels) -> np.ndarray:
    """(n,) int64 class indices from names in ``ECS_CLASSES`` or from indices 0..8."""
    labels = np.asarray(labels)
    if labels.dtype.kind in "iu":
        out = labels.astype(np.int64)
        bad = (out < 0) | (out >= len(ECS_CLASSES))
        if bad.any():
            raise ValueError(
                f"class index {int(out[bad][0])} at position {int(np.flatnonzero(bad)[0])} is "
                f"outside 0..{len(ECS_CLASSES) - 1}"
            )
        return out
    lookup = {name: k for k, name in enumerate(ECS_CLASSES)}
    try:
        return np.array([lookup[str(v)] for v in labels.ravel()], dtype=np.int64)
    except KeyError as exc:
        raise ValueError(
            f"unknown ECS class {exc.args[0]!r}; expected one of {ECS_CLASSES}"
        ) from None


def as_sections(raw, what: str = "raw") -> np.ndarray:
    """(n, 15, 19) float64 view/copy of (n, 285) or (n, 15, 19) frames; errors say the shape."""
    array = np.asarray(raw, dtype=np.float64)
    if array.ndim == 2 and array.shape[1] == RAW_PER_FRAME:
        array = array.reshape(array.shape[0], N_SECTIONS, N_RAW)
    elif not (array.ndim == 3 and array.shape[1:] == (N_SECTIONS, N_RAW)):
        raise ValueError(
            f"{what} frames have shape {array.shape}; expected (n, {RAW_PER_FRAME}) or "
            f"(n, {N_SECTIONS}, {N_RAW}): 15 sections x (16 FA-I taxels + 3 SA-II)"
        )
    if not np.isfinite(array).all():
        row = int(np.flatnonzero(~np.isfinite(array).reshape(array.shape[0], -1).all(axis=1))[0])
        raise ValueError(f"{what} frames hold a non-finite value (first in frame {row})")
    return array


def initial_baseline(raw, samples: int = BASELINE_SAMPLES) -> np.ndarray:
    """X̄ (15, 19): mean of the last third of the first `samples` frames (Algorithm 1)."""
    frames = as_sections(raw)
    if samples < 3:
        raise ValueError(f"baseline samples must be >= 3, got {samples}")
    if frames.shape[0] < samples:
        raise ValueError(
            f"{frames.shape[0]} frames are too few for the baseline: Algorithm 1 needs the "
            f"first {samples} ({samples / FRAME_RATE_HZ:.1f} s at {FRAME_RATE_HZ:.0f} Hz)"
        )
    tail = samples // 3
    # Algorithm 1: X̄ = Σ_{i=-L1/3}^{-1} g_i^raw / (L1/3)
    return frames[samples - tail : samples].mean(axis=0)


def filter_signals(
    raw,
    baseline,
    *,
    t1: float = DEFAULT_T1,
    t2: float = DEFAULT_T2,
    window: int = MOVING_AVERAGE,
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1's main loop over consecutive frames: (filtered (n, 15, 19), contact (n, 15)).

    `baseline`: X̄ (15, 19) or (285,). Filtered signals are in counts relative to X̄, SA-II
    zeroed in sections without contact; `contact` is True where eq. 1 or eq. 2 passes.
    """
    frames = as_sections(raw)
    base = np.asarray(baseline, dtype=np.float64)
    if base.size != RAW_PER_FRAME:
        raise ValueError(f"baseline has shape {base.shape}; expected ({N_SECTIONS}, {N_RAW})")
    if window < 1:
        raise ValueError(f"moving-average window must be >= 1, got {window}")
    # Algorithm 1: ĝ = g_raw - X̄ (initialized signals)
    initialized = frames - base.reshape(N_SECTIONS, N_RAW)
    # Algorithm 1: g̃ = Σ g⁶ / 6, the buffer starting with zeros (a causal running mean)
    summed = np.cumsum(initialized, axis=0)
    filtered = summed.copy()
    filtered[window:] -= summed[:-window]
    filtered /= window
    # eq. 1: g̃_FA-I = Σ_r Σ_c R^{r,c};  eq. 2: |g̃_SA-II| = sqrt(ΔBx² + ΔBy² + ΔBz²)
    fa_sum = filtered[..., :N_TAXELS].sum(axis=-1)
    sa_norm = np.sqrt((filtered[..., N_TAXELS:] ** 2).sum(axis=-1))
    contact = (np.abs(fa_sum) >= t1) | (sa_norm >= t2)
    # Algorithm 1: SA-II = 0 where |g̃_FA-I| < T1 and |g̃_SA-II| < T2
    filtered[..., N_TAXELS:] *= contact[..., None]
    return filtered, contact


def sectionwise_features(filtered) -> np.ndarray:
    """(n, 15, 33) frames: the 19 filtered signals then the 14 SWF (eqs. 3-5), see the module."""
    g = as_sections(filtered, "filtered")
    n = g.shape[0]
    taxels = g[..., :N_TAXELS].reshape(n, N_SECTIONS, GRID, GRID)  # [.., r-1, c-1]
    shear = g[..., N_TAXELS:]
    index = np.arange(1, GRID + 1, dtype=np.float64)
    out = np.empty((n, N_SECTIONS, N_FEATURES), dtype=np.float64)
    out[..., :N_RAW] = g
    # eq. 3: x_e = Σ e·c·R^{r,c} / 16,  y_e = Σ e·r·R^{r,c} / 16
    out[..., 19] = TAXEL_PITCH_MM * (taxels * index[None, None, None, :]).sum(axis=(2, 3)) / 16
    out[..., 20] = TAXEL_PITCH_MM * (taxels * index[None, None, :, None]).sum(axis=(2, 3)) / 16
    # eq. 4: SR = Σ R^{r,c}
    sr = g[..., :N_TAXELS].sum(axis=-1)
    out[..., 21] = sr
    # eq. 5: dFA = SR_n - SR_{n-1}  (0 at the first frame)
    dfa = np.zeros_like(sr)
    dfa[1:] = sr[1:] - sr[:-1]
    out[..., 22] = dfa
    # eq. 4: SFA^{x,y,z} = ΔB^{x,y,z} / SR  (0 where |SR| < SR_MIN)
    usable = np.abs(sr) >= SR_MIN
    safe_sr = np.where(usable, sr, 1.0)
    out[..., 23:26] = np.where(usable[..., None], shear / safe_sr[..., None], 0.0)
    # eq. 5: dSA^{x,y,z} = ΔB_n - ΔB_{n-1}  (0 at the first frame)
    dsa = np.zeros_like(shear)
    dsa[1:] = shear[1:] - shear[:-1]
    out[..., 26:29] = dsa
    # tactile events: |dFA| > |F| = 20, |dSA^i| > |S^i| = 20, signed
    out[..., 29] = np.sign(dfa) * (np.abs(dfa) > EVENT_THRESHOLD)
    out[..., 30:33] = np.sign(dsa) * (np.abs(dsa) > EVENT_THRESHOLD)
    return out


@dataclass(frozen=True)
class ECSFeatures:
    """Algorithm 1 + SWF of one recording.

    frames: (m, 15, 33) or (m, 15, 19) float64; contact: (m, 15) bool; baseline: X̄ (15, 19)
    counts; first_frame: index in the recording of frames[0] (= the baseline samples, since
    the main loop starts after initialization): labels and trial ids of the recording's
    frames ``first_frame:`` pair with ``frames``.
    """

    frames: np.ndarray
    contact: np.ndarray
    baseline: np.ndarray
    first_frame: int


def algorithm1(
    raw,
    *,
    samples: int = BASELINE_SAMPLES,
    t1: float = DEFAULT_T1,
    t2: float = DEFAULT_T2,
    window: int = MOVING_AVERAGE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(filtered, contact, baseline) of the main-loop frames ``raw[samples:]`` of a recording."""
    frames = as_sections(raw)
    baseline = initial_baseline(frames, samples)
    filtered, contact = filter_signals(frames[samples:], baseline, t1=t1, t2=t2, window=window)
    return filtered, contact, baseline


def recording_features(
    raw,
    *,
    swf: bool = True,
    samples: int = BASELINE_SAMPLES,
    t1: float = DEFAULT_T1,
    t2: float = DEFAULT_T2,
    window: int = MOVING_AVERAGE,
) -> ECSFeatures:
    """Algorithm 1 then the SWF for a whole recording: 15 x 33 frames (15 x 19 without SWF)."""
    filtered, contact, baseline = algorithm1(raw, samples=samples, t1=t1, t2=t2, window=window)
    frames = sectionwise_features(filtered) if swf else filtered
    return ECSFeatures(frames=frames, contact=contact, baseline=baseline, first_frame=samples)


class LiveFeatures:
    """Algorithm 1 + SWF one frame at a time (the live loops: the closed-loop grasp of eq. 6,
    handover, ball hit), equal to ``recording_features`` on the same frames (tested).

    ``feed(raw)`` takes one raw (285,) or (15, 19) frame: during the first `samples` frames
    it collects the initialization window and returns None; from then on it returns the
    frame's (15, 33) features (15 x 19 without `swf`) and keeps ``filtered`` (15, 19: the
    filtered signals, SA-II gated, counts), ``contact`` (15,) and ``baseline`` X̄ (15, 19).
    ``reset()`` starts a new initialization (the handover's pre-ECS phase re-baselines on the
    held object). ``state()`` / ``load_state`` round-trip through JSON.

    The arithmetic is the batch code's, operation for operation: the moving average is the
    difference of running sums (``filter_signals``' cumsum), the SWF come from
    ``sectionwise_features`` on this frame and the previous one.
    """

    def __init__(
        self,
        *,
        swf: bool = True,
        samples: int = BASELINE_SAMPLES,
        t1: float = DEFAULT_T1,
        t2: float = DEFAULT_T2,
        window: int = MOVING_AVERAGE,
    ) -> None:
        if samples < 3 or window < 1:
            raise ValueError(f"samples must be >= 3 and window >= 1, got {samples}, {window}")
        self.swf, self.samples, self.t1, self.t2, self.window = swf, samples, t1, t2, window
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next `samples` frames initialize the baseline anew."""
        self._init: list[np.ndarray] = []
        self.baseline: np.ndarray | None = None
        self._sum = np.zeros((N_SECTIONS, N_RAW))
        self._sums: list[np.ndarray] = []  # the last `window` running sums, oldest first
        self._previous: np.ndarray | None = None  # the last frame's filtered signals
        self.filtered: np.ndarray | None = None
        self.contact: np.ndarray | None = None
        self.frames = 0  # main-loop frames fed since the baseline

    @property
    def ready(self) -> bool:
        """True once the baseline is in (feed returns features)."""
        return self.baseline is not None

    def feed(self, raw) -> np.ndarray | None:
        frame = as_sections(np.asarray(raw).reshape(1, -1), "live")[0]
        if self.baseline is None:
            self._init.append(frame)
            if len(self._init) == self.samples:
                self.baseline = initial_baseline(np.stack(self._init), self.samples)
                self._init = []
            return None
        # Algorithm 1: ĝ = g_raw - X̄, then g̃ = Σ g⁶ / 6 as running-sum differences
        self._sum = self._sum + (frame - self.baseline)
        self._sums.append(self._sum)
        filtered = self._sum.copy()
        if len(self._sums) > self.window:
            filtered -= self._sums.pop(0)
        filtered /= self.window
        fa_sum = filtered[None, :, :N_TAXELS].sum(axis=-1)[0]  # eq. 1
        sa_norm = np.sqrt((filtered[None, :, N_TAXELS:] ** 2).sum(axis=-1))[0]  # eq. 2
        contact = (np.abs(fa_sum) >= self.t1) | (sa_norm >= self.t2)
        filtered[:, N_TAXELS:] *= contact[:, None]
        self.filtered, self.contact = filtered, contact
        self.frames += 1
        if not self.swf:
            self._previous = filtered
            return filtered.copy()
        pair = filtered[None] if self._previous is None else np.stack([self._previous, filtered])
        self._previous = filtered
        return sectionwise_features(pair)[-1]

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> dict:
        def rows(a):
            return None if a is None else a.tolist()

        return {
            "init": [f.tolist() for f in self._init], "baseline": rows(self.baseline),
            "sum": self._sum.tolist(), "sums": [s.tolist() for s in self._sums],
            "previous": rows(self._previous), "filtered": rows(self.filtered),
            "contact": rows(self.contact), "frames": self.frames,
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        def array(v, dtype=np.float64):
            return None if v is None else np.asarray(v, dtype=dtype)

        self._init = [np.asarray(f, dtype=np.float64) for f in state["init"]]
        self.baseline = array(state["baseline"])
        self._sum = np.asarray(state["sum"], dtype=np.float64)
        self._sums = [np.asarray(s, dtype=np.float64) for s in state["sums"]]
        self._previous = array(state["previous"])
        self.filtered = array(state["filtered"])
        self.contact = array(state["contact"], bool)
        self.frames = int(state["frames"])
