"""The scripted (threshold) grasp: phases, servo targets, the pressure threshold."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from devrobot.control.grasp_script import PHASES, ScriptedGrasp
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.hands.hand import Hand

MODEL = hand_model("tendon13")


class FakeHand:
    """Servo targets only; the hand's own actuation rule (`Hand.finger_targets`)."""

    finger_targets = Hand.finger_targets

    def __init__(self) -> None:
        self.model = MODEL
        self.servo_names = MODEL.servo_names
        self.targets: dict[str, float] = {}
        self.open()

    def open(self) -> None:
        self.targets = {name: MODEL.open_servo_deg.get(name, 0.0) for name in self.servo_names}

    def set_tilt(self, deg: float) -> None:
        assert deg == 0.0

    def set_servo_targets(self, targets: dict[str, float]) -> None:
        self.targets.update(targets)

    def servo_targets_deg(self) -> dict[str, float]:
        return dict(self.targets)

    def servo_angles_deg(self) -> np.ndarray:
        return np.array([self.targets[n] for n in self.servo_names])


class FakeScene:
    """What the script touches: objects, the hand's servo targets, sensors, a control step."""

    def __init__(self, pressure: np.ndarray | None = None) -> None:
        self.model = MODEL
        self.object = None
        self.hand = FakeHand()
        self.steps = 0
        self.pressure = np.zeros(15) if pressure is None else pressure

    @property
    def targets(self) -> dict[str, float]:
        return self.hand.targets

    def place_object(self, name):
        self.object = SimpleNamespace(name=name)

    def remove_object(self):
        self.object = None

    def read_sensors(self):
        return SimpleNamespace(pressure=self.pressure)

    def advance(self, n, on_step=None, next_due_step=None):
        self.steps += n


def run(script: ScriptedGrasp, scene: FakeScene) -> list[dict]:
    script.reset(scene)
    records = []
    while not script.done:
        records.append(script.cycle(scene))
    return records


def test_phases_targets_and_records():
    scene = FakeScene()
    records = run(ScriptedGrasp("sphere-60", close_cycles=18, hold_cycles=2), scene)
    assert scene.steps == len(records) == 3 + 5 + 18 + 2 + 8  # one control step per cycle
    assert [r["phase"] for r in records] == [
        p for p, n in zip(PHASES, (3, 5, 18, 2, 8)) for _ in range(n)
    ]
    present = [r["object_present"] for r in records]
    assert present == [False] * 3 + [True] * 25 + [False] * 8
    ramp = [r["flexor_deg"][0] for r in records if r["phase"] == "close"]
    assert ramp == [min(10.0 * (k + 1), 160.0) for k in range(18)]  # 10 deg a cycle to 160
    assert scene.targets["index_flexor"] == 0.0  # released: back to the open pose
    script = ScriptedGrasp("sphere-60", close_cycles=16, hold_cycles=1)
    held = FakeScene()
    script.reset(held)
    for _ in range(3 + 5 + 16):
        script.cycle(held)
    open_ext = MODEL.open_servo_deg["index_extensor"]
    assert held.targets["index_flexor"] == 160.0
    assert held.targets["index_extensor"] == pytest.approx(open_ext - 0.45 * 160.0)
    assert held.targets["thumb_opposition"] == MODEL.open_servo_deg["thumb_opposition"]


def test_empty_phases_are_skipped_and_state_round_trips():
    script = ScriptedGrasp("box-50x50x80", close_cycles=0, hold_cycles=0, open_cycles=0)
    assert [script.phase_at(k) for k in range(7)] == ["settle"] * 5 + ["release"] * 2
    records = run(script, FakeScene())
    assert records[0]["phase"] == "settle" and records[0]["object_present"]
    copy = ScriptedGrasp("box-50x50x80", close_cycles=0, hold_cycles=0, open_cycles=0)
    copy.load_state(script.state())
    assert copy.state() == script.state() and copy.done
    with pytest.raises(ValueError, match="settle"):
        ScriptedGrasp("x", settle_cycles=0)


def test_threshold_stops_the_fingers_that_feel_the_object():
    pressure = np.zeros(15)
    pressure[MODEL.pad_names.index("index_tip")] = 300  # only the index feels it
    scene = FakeScene(pressure)
    records = run(ScriptedGrasp("sphere-60", close_cycles=6, stop_counts=200), scene)
    last_close = [r for r in records if r["phase"] == "close"][-1]
    fingers = [f.name for f in MODEL.fingers]
    assert last_close["flexor_deg"][fingers.index("index")] == 0.0
    assert last_close["flexor_deg"][fingers.index("middle")] == 60.0
    assert last_close["closing"] == 4
