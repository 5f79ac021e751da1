"""iCub facts as named data: motor names, joint limits, skin port layouts.

Pure data, no pybullet: the simulator, the dump writer and the offline pipeline all read it.
Angles are in degrees (the YARP boundary); slots are 0-based unless a name says otherwise.
"""

from __future__ import annotations

import numpy as np

ARM_MOTORS: tuple[str, ...] = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow",
    "wrist_prosup",
    "wrist_pitch",
    "wrist_yaw",
    "hand_finger",
    "thumb_oppose",
    "thumb_proximal",
    "thumb_distal",
    "index_proximal",
    "index_distal",
    "middle_proximal",
    "middle_distal",
    "pinky",
)
"""The 16 motors of one iCub arm, in the order of `/icubSim/<side>_arm/state:o`."""

TORSO_MOTORS: tuple[str, ...] = ("torso_yaw", "torso_roll", "torso_pitch")
"""The 3 torso motors, in the order of `/icubSim/torso/state:o`."""

SIDES: tuple[str, ...] = ("left", "right")

# SPEC 2.1: iCub_SIM limits (degrees).
ICUBSIM_ARM_LIMITS = np.array(
    [
        [-95, 0, -37, 15.5, -90, -90, -20, 0, 10, 0, 0, 0, 0, 0, 0, 0],
        [10, 160.8, 80, 106, 90, 0, 40, 60, 90, 90, 180, 90, 180, 90, 180, 270],
    ],
    dtype=float,
).T
"""(16, 2) min/max per arm motor, degrees (iCub_SIM)."""

ICUBSIM_TORSO_LIMITS = np.array([[-50, 50], [-30, 30], [-10, 70]], dtype=float)
"""(3, 2) min/max for torso yaw, roll, pitch, degrees (iCub_SIM)."""

# Seed 001 Table 3.1: the ranges the thesis normalized joints with (degrees).
THESIS_NORMALIZATION_RANGES = np.array(
    [
        [-90, 10],  # shoulder vertical
        [0, 160],  # shoulder horizontal
        [-35, 80],  # shoulder rotating
        [15, 105],  # elbow
        [-90, 90],  # elbow rotating (wrist_prosup)
        [-90, 0],  # wrist horizontal
        [-20, 40],  # wrist vertical
        [0, 60],  # fingers spread
        [10, 90],  # thumb oppose
        [0, 90],  # thumb proximal
        [0, 180],  # thumb distal
        [0, 90],  # index proximal
        [0, 180],  # index distal
        [0, 90],  # middle proximal
        [0, 180],  # middle distal
        [0, 270],  # ring + little
    ],
    dtype=float,
)
"""(16, 2) min/max per arm motor used by the thesis for [0, 1] normalization (Table 3.1)."""

# Seed 001 Table 3.2 mapped onto motors (SPEC 3.1). The table's labels are loose:
#   "shoulder vertical"  -> shoulder_pitch      "shoulder horizontal" -> shoulder_roll
#   "shoulder rotating"  -> elbow ([85, 105] only fits the elbow's [15.5, 106])
#   "elbow rotating"     -> wrist_prosup        "wrist vertical"      -> wrist_pitch
#   "wrist horizontal"   -> wrist_yaw           "fingers spreading"   -> hand_finger
THESIS_BABBLING_RANGES: dict[str, tuple[float, float]] = {
    "shoulder_pitch": (-35.0, 0.0),
    "shoulder_roll": (0.0, 60.0),
    "elbow": (85.0, 105.0),
    "wrist_prosup": (-10.0, 30.0),
    "wrist_pitch": (-30.0, 0.0),
    "wrist_yaw": (-15.0, 15.0),
    "hand_finger": (40.0, 58.0),
}
"""Babbled motor -> (min, max) degrees, seed 001 Table 3.2 with the mapping above."""

RANDOM_STEP_SIZES: tuple[int, ...] = (5, 8, 10, 12, 15, 20, 30)
"""Seed 001 §3.5: candidate step sizes k (degrees)."""

# ---------------------------------------------------------------------------------------------
# Skin ports (SPEC 2.2)
SLOTS_PER_CHIP = 12
THERMAL_PAD_OFFSETS: tuple[int, ...] = (6, 10)
TAXEL_OFFSETS: tuple[int, ...] = tuple(o for o in range(SLOTS_PER_CHIP) if o not in (6, 10))
CENTRE_TAXEL_OFFSET = 3

CHAIN_JOINTS: dict[str, tuple[int, ...]] = {
    "forearm": tuple(range(0, 5)),
    "hand": tuple(range(5, 16)),
}
"""Arm joints (indices into `ARM_MOTORS`) of each proprioceptive chain (seed 001 §5.2): a
"forearm" SOM learns shoulder and elbow (0-4), a "hand" SOM wrist and fingers (5-15)."""

SKIN_PARTS: tuple[str, ...] = ("left_hand", "left_forearm", "right_hand", "right_forearm")
HAND_PORT_SIZE = 192
FOREARM_PORT_SIZE = 384

FINGERTIP_ORDER: tuple[str, ...] = ("index", "middle", "ring", "little", "thumb")
HAND_FINGERTIP_CHIP_SLOTS: tuple[int, ...] = (0, 1, 2, 3, 4)  # port slots 0-59
HAND_PALM_CHIP_SLOTS: tuple[int, ...] = (8, 9, 10, 11)  # port slots 96-143
HAND_CHIP_SLOTS: tuple[int, ...] = HAND_FINGERTIP_CHIP_SLOTS + HAND_PALM_CHIP_SLOTS
"""Chip-slot index (port slot // 12) of each of the hand's 9 chips, in chip order."""

# Always-zero ranges of the forearm port, 1-based inclusive (seed 001 §3.1).
FOREARM_ALWAYS_ZERO_1BASED: tuple[tuple[int, int], ...] = (
    (193, 204),
    (217, 252),
    (265, 288),
    (325, 336),
    (361, 384),
)


def _forearm_chip_slots() -> tuple[int, ...]:
    dead = np.zeros(FOREARM_PORT_SIZE, dtype=bool)
    for first, last in FOREARM_ALWAYS_ZERO_1BASED:
        dead[first - 1 : last] = True
    per_chip = dead.reshape(-1, SLOTS_PER_CHIP).all(axis=1)
    return tuple(int(i) for i in np.flatnonzero(~per_chip))


FOREARM_CHIP_SLOTS: tuple[int, ...] = _forearm_chip_slots()
"""Chip-slot index of each of the forearm's 23 real triangles, in chip order."""

PORT_SIZE: dict[str, int] = {"hand": HAND_PORT_SIZE, "forearm": FOREARM_PORT_SIZE}
CHIP_SLOTS: dict[str, tuple[int, ...]] = {"hand": HAND_CHIP_SLOTS, "forearm": FOREARM_CHIP_SLOTS}


def part_kind(part: str) -> str:
    """'left_hand' -> 'hand', 'right_forearm' -> 'forearm'."""
    return part.split("_", 1)[1]


def chip_names(part: str, n_chips: int) -> list[str]:
    """Tick labels per chip: fingertip and palm names on a hand, indices on a forearm."""
    if part_kind(part) == "hand":
        names = [f"{k} {f}" for k, f in enumerate(FINGERTIP_ORDER)]
        names += [f"{k} palm {k - len(FINGERTIP_ORDER)}" for k in range(len(names), n_chips)]
        return names[:n_chips]
    return [str(k) for k in range(n_chips)]


def live_slot_mask(kind: str) -> np.ndarray:
    """Boolean mask over a port vector: True for the slots that can ever be non-zero."""
    mask = np.zeros(PORT_SIZE[kind], dtype=bool)
    for chip in CHIP_SLOTS[kind]:
        for offset in TAXEL_OFFSETS:
            mask[chip * SLOTS_PER_CHIP + offset] = True
    return mask


def skin_port_name(part: str, prefix: str = "/icubSim") -> str:
    return f"{prefix}/skin/{part}_comp"


def arm_port_name(side: str, prefix: str = "/icubSim") -> str:
    return f"{prefix}/{side}_arm/state:o"


def torso_port_name(prefix: str = "/icubSim") -> str:
    return f"{prefix}/torso/state:o"
