"""Replay a dataset in simulation: put the robot into each sample's configuration (kinematic,
no dynamics) and check that the skin agrees with the sample's touch labels.

This is `devrobot dataset validate --replay`: a label is trusted when the simulated skin in the
sample's joint configuration feels the same chips. Disagreements come from mislabelled pairs
(a touch paired with the wrong joint sample), from contacts the dynamic recording held with
almost no penetration (the kinematic skin feels penetration, not solver forces), or from a
different robot model (dumps of a real iCub). Touch means surfaces within
`SkinConfig.contact_margin` in both the recording and the replay.

The verdict (`ReplayResult.verdict`): a dataset passes when the replay contradicts the touch /
no-touch label of at most `TOUCH_TOLERANCE` of the samples and the set of touched skin parts of
at most `PART_TOLERANCE`. Labels paired with the wrong joints fail by far (a no-touch pose under
touch labels disagrees on > 90 % of the samples); honest recordings stay below (a 120-s
random babbling session, seed 1, every skin sample: touch 0.3 %, parts 0.9 %). The share of
samples where some chip differs is not part of the rule: in pressure mode the dynamic contact
presses a footprint over neighbouring chips that the force-free replay (geometry only) does not
reach, so it is high on correct labels too.

Each sample is replayed from the rest pose, as in a fresh world: PyBullet keeps a pair's contact
points across teleports while the pair stays within the breaking threshold, so replaying the
samples one after the other would let a sample inherit near-contacts of the one before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devrobot.config import PhysicsConfig, SkinConfig, TorsoConfig
from devrobot.icub import CHIP_SLOTS, SKIN_PARTS, part_kind
from devrobot.progress import Progress, current

_SIZES = [len(CHIP_SLOTS[part_kind(p)]) for p in SKIN_PARTS]
_PART_COLUMNS = [(sum(_SIZES[:k]), sum(_SIZES[: k + 1])) for k in range(len(SKIN_PARTS))]
REPLAY_QUERY_THRESHOLD = 0.08  # contact breaking threshold: near pairs are reported too
TOUCH_TOLERANCE = 0.02
"""Largest share of samples whose touch / no-touch label the replay may contradict."""
PART_TOLERANCE = 0.05
"""Largest share of samples whose set of touched skin parts may differ from the replay's."""


@dataclass
class ReplayResult:
    """Per-sample agreement between the dataset labels and the replayed skin."""

    rows: np.ndarray  # (n,) dataset row indices replayed
    label_chips: np.ndarray  # (n, 64) bool, parts in SKIN_PARTS order
    replay_chips: np.ndarray  # (n, 64) bool: what the simulated skin feels

    @property
    def label_touch(self) -> np.ndarray:
        return self.label_chips.any(axis=1)

    @property
    def replay_touch(self) -> np.ndarray:
        return self.replay_chips.any(axis=1)

    @property
    def chip_disagreements(self) -> np.ndarray:
        """(n,) number of chips that disagree."""
        return (self.label_chips != self.replay_chips).sum(axis=1)

    def _parts(self, chips: np.ndarray) -> np.ndarray:
        return np.stack([chips[:, a:b].any(axis=1) for a, b in _PART_COLUMNS], axis=1)

    @property
    def touch_disagreement_rate(self) -> float:
        """Samples whose touch / no-touch label differs from the replay."""
        return float(np.mean(self.label_touch != self.replay_touch)) if len(self.rows) else 0.0

    @property
    def part_disagreement_rate(self) -> float:
        """Samples where the set of touched skin parts differs."""
        if not len(self.rows):
            return 0.0
        differ = self._parts(self.label_chips) != self._parts(self.replay_chips)
        return float(np.mean(differ.any(axis=1)))

    @property
    def chip_disagreement_rate(self) -> float:
        """Samples where some chip differs. The footprint grows with force and the replay
        knows no force (only the geometry: compliance x penetration), while the dynamic solver
        presses harder, so neighbour chips differ far more often than touched parts do; use the
        touch and part rates to validate labels."""
        return float(np.mean(self.chip_disagreements > 0)) if len(self.rows) else 0.0

    def passes(
        self, touch_tolerance: float = TOUCH_TOLERANCE, part_tolerance: float = PART_TOLERANCE
    ) -> bool:
        """The pass rule: touch and touched-part disagreement rates within the tolerances."""
        return (
            self.touch_disagreement_rate <= touch_tolerance
            and self.part_disagreement_rate <= part_tolerance
        )

    def verdict(
        self, touch_tolerance: float = TOUCH_TOLERANCE, part_tolerance: float = PART_TOLERANCE
    ) -> str:
        """One line: PASS / FAIL, the two rates of the rule against their tolerances, and what
        the chip-level figure means."""
        word = "PASS" if self.passes(touch_tolerance, part_tolerance) else "FAIL"
        return (
            f"{word}: the replay contradicts the touch label of {self.touch_disagreement_rate:.2%}"
            f" of {len(self.rows):,} samples (pass <= {touch_tolerance:.0%}) and the touched "
            f"parts of {self.part_disagreement_rate:.2%} (pass <= {part_tolerance:.0%}); some "
            f"chip differs on {self.chip_disagreement_rate:.2%}, the pressure footprint on "
            f"neighbour chips that the force-free replay does not feel, not a label error"
        )

    def worst(self, k: int = 20) -> np.ndarray:
        """Indices into `rows` of the k samples with the most disagreeing chips."""
        order = np.argsort(-self.chip_disagreements, kind="stable")
        return order[: min(k, int((self.chip_disagreements > 0).sum()))]


def replay_labels(
    joints_deg: np.ndarray,
    chips: np.ndarray,
    *,
    torso: TorsoConfig | None = None,
    skin: SkinConfig | None = None,
    rows: np.ndarray | None = None,
    progress: Progress | None = None,
) -> ReplayResult:
    """Replay (n, 32) arm configurations (degrees) and compare with (n, 64) binary chips
    (parts in SKIN_PARTS order). The torso and frozen motors take the rest pose.
    `progress(done, n)` (see `devrobot.progress`) is called after each replayed sample."""
    from devrobot.sim.scene import SelfTouchScene  # pybullet: only the replay needs it

    progress = current(progress)
    scene = SelfTouchScene(
        PhysicsConfig(contact_breaking_threshold=REPLAY_QUERY_THRESHOLD),
        torso or TorsoConfig(),
        skin or SkinConfig(),
    )
    try:
        base = scene.torso.rest_motors_deg.copy()
        n = len(joints_deg)
        replayed = np.zeros((n, chips.shape[1]), dtype=bool)
        for i in range(n):
            # back through the rest pose first, as in a fresh world: PyBullet keeps a pair's
            # contact points across teleports while it stays within the breaking threshold, so
            # a sample would inherit near-contacts anchored in the previous configuration
            scene.set_configuration(base)
            scene.backend.detect_collisions()
            motors = base.copy()
            motors[3:35] = joints_deg[i]
            scene.set_configuration(scene.torso.clip_motors(motors))
            felt = scene.chips_touched()
            replayed[i] = np.concatenate([felt[p] for p in SKIN_PARTS])
            if progress is not None:
                progress(i + 1, n)
    finally:
        scene.close()
    return ReplayResult(
        rows=np.arange(n) if rows is None else np.asarray(rows),
        label_chips=chips.astype(bool),
        replay_chips=replayed,
    )
