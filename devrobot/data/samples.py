"""The table every synchronization method produces and preprocessing consumes.

One row = one paired sample: the joint state of both arms and the four skin port vectors at one
instant. Pure numpy; no pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devrobot.icub import PORT_SIZE, SKIN_PARTS, part_kind


@dataclass
class SyncedSamples:
    """Paired proprioceptive/tactile samples.

    time: (n,) seconds, the instant each row describes (the skin sample's stamp for skin-driven
        methods, the rounded merge time for the thesis method), epoch included.
    joints: (n, 32) degrees, left arm motors 0-15 then right arm motors 0-15 (iCub order).
    skin: part -> (n, 192) for hands, (n, 384) for forearms, raw port values 0..255.
    time_error: (n,) seconds, estimated |time of the joint state used - time of the skin state
        used| for each row (0 where exact; NaN where unknown).
    method: name of the synchronization method that produced the table.
    info: free-form counts of what the method did (rows kept, filled, dropped, ...).
    """

    time: np.ndarray
    joints: np.ndarray
    skin: dict[str, np.ndarray]
    time_error: np.ndarray
    method: str
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.time)
        if self.joints.shape != (n, 32):
            raise ValueError(f"joints must be ({n}, 32), got {self.joints.shape}")
        for part in SKIN_PARTS:
            shape = (n, PORT_SIZE[part_kind(part)])
            if part not in self.skin or self.skin[part].shape != shape:
                got = None if part not in self.skin else self.skin[part].shape
                raise ValueError(f"skin[{part!r}] must be {shape}, got {got}")
        if self.time_error.shape != (n,):
            raise ValueError(f"time_error must be ({n},), got {self.time_error.shape}")

    def __len__(self) -> int:
        return len(self.time)
