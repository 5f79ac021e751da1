"""The grasp-learning experiment of seed 004 (Fig. 4, Fig. 8): a ligand-receptor network
drives the tendon hand, one learning cycle per control step (0.08 s).

Schedule of one run (cycles, all configurable): fingers fully extended -> the object is placed
on the palm (`place_cycle`) -> exploration, grasp, hold -> the holding test: the palm tilts
+30 deg (fingertips down) over `tilt_cycles` and stays tilted `hold_cycles` (2 s) while the
network keeps running; the object must stay within `hold_tolerance` (m) of where it was, in
the palm frame -> the palm levels -> the object is taken away (`remove_cycle`, 160 as in
Fig. 8) -> the hand re-opens and exploration restarts.

The network sees 16 inputs (devrobot.control.genome.SENSOR_NAMES): the 15 FSR readings of the
hand folded as palm, 5 tips, 4 mid-finger, the mean of the 5 back-of-hand pads, each as a
share of its full range (count / 1023), and 5 bend angles / 90 deg. Its 10 motor activities
move each finger's flexor servo by +-`servo_step_deg` per cycle and the extensor by
-`extensor_ratio` times that (the antagonist pays out as the flexor winds). The default step,
48 deg (20 % of the flexor's travel; devrobot.config.ActuationSettings says why), lets the
random walk of exploration reach the object within a few cycles.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from devrobot.config import ActuationSettings, GraspSchedule
from devrobot.control.ligand import SENSOR_NAMES, LigandReceptorNetwork, finger_commands


@dataclass
class CycleRecord:
    """What one learning cycle did (per-cycle rows of the experiment's figures)."""

    cycle: int
    time: float
    object_present: bool
    tilt_deg: float
    fired_random: int
    fired_self: int
    n_motor: int
    commands: list[int]
    finger_force: float  # N, sum over the finger pads (not palm / back)
    palm_force: float
    contacts: int
    fingers: int  # fingers (thumb included) touching the object

    def to_dict(self) -> dict:
        return asdict(self)


def sensor_field(model, pressure: np.ndarray, bend: np.ndarray) -> np.ndarray:
    """The 16 network inputs in [0, 1] from the hand's 15 pad counts and 5 bends (deg)."""
    share = pressure / float(model.pressure_counts)
    pad = {name: share[k] for k, name in enumerate(model.pad_names)}
    bends = {b.name.removesuffix("_bend"): bend[k] / 90.0 for k, b in enumerate(model.bends)}
    back = np.mean([v for name, v in pad.items() if name.startswith("back_")])
    values = []
    for name in SENSOR_NAMES:
        if name == "palm":
            values.append(pad["palm"])
        elif name.startswith("tip_"):
            values.append(pad[f"{name[4:]}_tip"])
        elif name.startswith("mid_"):
            values.append(pad[f"{name[4:]}_middle"])
        elif name.startswith("bend_"):
            values.append(bends[name[5:]])
        else:
            values.append(back)
    return np.clip(np.asarray(values, dtype=float), 0.0, 1.0)


class GraspLearningRun:
    """One learning run on a `GraspScene`: the network, the schedule, the records.

    A driver in the sense of `devrobot.grasp_session`: `reset(scene)`, then `cycle(scene)`
    until `done`; `state()` / `load_state()` for checkpoints."""

    def __init__(
        self,
        network: LigandReceptorNetwork,
        object_name: str,
        schedule: GraspSchedule | None = None,
        actuation: ActuationSettings | None = None,
    ) -> None:
        self.network = network
        self.object_name = object_name
        self.schedule = schedule or GraspSchedule()
        self.actuation = actuation or ActuationSettings()
        self.cycle_index = 0
        self.records: list[CycleRecord] = []
        self.hold_reference: list[float] | None = None  # object in the palm frame at test start
        self.hold_success: bool | None = None
        self.hold_force: float | None = None
        self._hold_forces: list[float] = []
        self._targets: dict[str, float] = {}
        self.weight_snapshots: dict[str, list] = {}  # cycle -> hidden->motor weights (Fig. 10)

    @property
    def done(self) -> bool:
        return self.cycle_index >= self.schedule.cycles

    def reset(self, scene) -> None:
        """Fingers fully extended, no object (Fig. 4a)."""
        scene.remove_object()
        scene.hand.set_tilt(0.0)
        scene.hand.open()
        self._targets = scene.hand.servo_targets_deg()

    def _move_fingers(self, scene, commands: np.ndarray) -> None:
        a = self.actuation
        self._targets = scene.hand.finger_targets(
            commands, a.servo_step_deg, a.extensor_ratio, a.limit_windup
        )
        scene.hand.set_servo_targets(self._targets)

    def cycle(self, scene, on_step=None, next_due_step=None) -> dict:
        """One learning cycle: schedule events, sense, network step, move, advance 0.08 s."""
        s = self.schedule
        k = self.cycle_index
        if k == s.place_cycle:
            scene.place_object(self.object_name)
        if k == s.remove_cycle:
            scene.remove_object()
        tilt = s.tilt_at(k)
        if tilt != scene.hand.tilt_deg:
            scene.hand.set_tilt(tilt)
        if s.tilt_cycle and k == s.tilt_cycle:
            where = scene.object_in_palm_frame()
            self.hold_reference = None if where is None else where.tolist()
        if k in s.snapshot_cycles:
            self.weight_snapshots[str(k)] = self.network.weights_hidden_motor.tolist()
        reading = scene.read_sensors()
        field = sensor_field(scene.model, reading.pressure, reading.bend)
        activities = self.network.step(field)
        commands = finger_commands(activities)
        self._move_fingers(scene, commands)
        scene.advance(1, on_step, next_due_step)
        finger_force = float(sum(reading.pad_force[j] for j in self._finger_pads(scene)))
        palm_force = float(reading.pad_force[scene.model.pad_names.index("palm")])
        if s.tilt_cycle and s.tilt_cycle + s.tilt_cycles <= k < s.hold_end:
            self._hold_forces.append(finger_force)
        if s.tilt_cycle and k == s.hold_end - 1:
            self._judge_hold(scene)
        record = CycleRecord(
            cycle=k, time=scene.time, object_present=scene.object is not None, tilt_deg=tilt,
            fired_random=int(self.network.fired_random), fired_self=int(self.network.fired_self),
            n_motor=int(self.network.n_motor), commands=commands.tolist(),
            finger_force=finger_force, palm_force=palm_force, contacts=scene.object_contacts(),
            fingers=scene.fingers_on_object(),
        )  # fmt: skip
        self.records.append(record)
        self.cycle_index += 1
        return record.to_dict()

    @staticmethod
    def _finger_pads(scene) -> list[int]:
        names = scene.model.pad_names
        return [names.index(p) for f in scene.model.fingers for p in f.pads]

    def _judge_hold(self, scene) -> None:
        """The holding test: still within `hold_tolerance` of the reference after the hold, and
        held by at least `min_fingers` fingers (not merely resting against fingers in its way)."""
        where = scene.object_in_palm_frame()
        if self.hold_reference is None or where is None:
            self.hold_success = False
        else:
            moved = float(np.linalg.norm(where - np.asarray(self.hold_reference)))
            enclosed = scene.fingers_on_object() >= self.schedule.min_fingers
            self.hold_success = moved <= self.schedule.hold_tolerance and enclosed
        self.hold_force = float(np.mean(self._hold_forces)) if self._hold_forces else 0.0

    # -- checkpoints ----------------------------------------------------------------------------
    def state(self) -> dict:
        return {
            "cycle_index": self.cycle_index, "network": self.network.state(),
            "records": [r.to_dict() for r in self.records], "targets": self._targets,
            "hold_reference": self.hold_reference, "hold_success": self.hold_success,
            "hold_force": self.hold_force, "hold_forces": self._hold_forces,
            "weight_snapshots": self.weight_snapshots,
        }  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.cycle_index = int(state["cycle_index"])
        self.network.load_state(state["network"])
        self.records = [CycleRecord(**r) for r in state["records"]]
        self._targets = {k: float(v) for k, v in state["targets"].items()}
        self.hold_reference = state["hold_reference"]
        self.hold_success = state["hold_success"]
        self.hold_force = state["hold_force"]
        self._hold_forces = list(state["hold_forces"])
        self.weight_snapshots = dict(state["weight_snapshots"])
