"""Grasp sessions on real physics: the three hand ports, the sidecar, kill + resume gives the
same bytes, blow-ups are recovered without recording garbage."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from devrobot.config import ConfigError, GraspSessionConfig, Morphology, from_dict, to_dict
from devrobot.control.grasp_script import PHASES, ScriptedGrasp
from devrobot.grasp_session import GraspSession
from devrobot.io.dump_reader import find_port_dumps, read_port_dump
from devrobot.io.groundtruth import read_groundtruth
from devrobot.sim.hands.builder import hand_model

pytestmark = pytest.mark.physics

SHORT = GraspSessionConfig(seed=1, flush_interval=1.0, snapshot_interval=0.4)
PORTS = hand_model("tendon13").ports()
WIDTHS = {PORTS["bend"]: 5, PORTS["pressure"]: 15, PORTS["motors"]: 13}


def scripted() -> ScriptedGrasp:
    """3 open + 5 settle + 16 close + 6 hold + 8 release = 38 cycles, 3.04 s."""
    return ScriptedGrasp("sphere-60", close_cycles=16, hold_cycles=6)


def every_file(out: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(out)): p.read_bytes()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name != "summary.json"  # wall time, resumed flag
    }


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("grasp") / "run"
    GraspSession(SHORT, out, scripted(), progress=False).run()
    return out


def test_session_writes_the_hand_ports_sidecar_and_summary(reference):
    ports = find_port_dumps(reference)
    assert sorted(ports) == sorted(WIDTHS)
    for port, folder in ports.items():
        dump = read_port_dump(folder)
        assert dump.data.problems.ok, dump.data.problems.summary()
        assert dump.info.type == "Bottle" and dump.info.stamp == "tx"
        assert [e[2] for e in dump.info.events] == [True, False]
        assert dump.data.values.shape[1] == WIDTHS[port]
        np.testing.assert_array_equal(dump.data.seq, np.arange(len(dump.data)))
        periods = np.diff(dump.data.stamp)  # 10-30 ms, on the 1/300 s physics grid
        dt = SHORT.physics.physics_dt
        assert periods.min() >= 0.010 - 1e-6 and periods.max() <= 0.030 + dt + 1e-6
    pressure = read_port_dump(ports[PORTS["pressure"]]).data.values
    assert pressure.max() > 100 and (pressure == np.rint(pressure)).all()  # counts
    gt = read_groundtruth(reference)
    assert gt["meta"]["kind"] == "grasp" and len(gt["meta"]["pads"]) == 15
    n = 38
    assert len(gt["step"]) == n and (np.diff(gt["step"]) == 24).all()  # 0.08 s at 300 Hz
    phases = list(gt["record.phase"])
    expected = [p for p, k in zip(PHASES, (3, 5, 16, 6, 8)) for _ in range(k)]
    assert phases == expected
    present = gt["object"] == "sphere-60"
    np.testing.assert_array_equal(present, gt["record.object_present"])
    assert present.sum() == 5 + 16 + 6 and (gt["object"][~present] == "").all()
    assert np.isnan(gt["object_pose"][~present]).all()
    pose = gt["object_pose"][present]
    assert np.isfinite(pose).all() and (np.abs(pose[:, :3]) < 0.2).all()
    np.testing.assert_allclose(np.linalg.norm(pose[:, 3:], axis=1), 1.0, atol=1e-9)
    assert (gt["contacts"][present] > 0).all() and (gt["contacts"][~present] == 0).all()
    assert (gt["pad_force"][present, 0] > 0).all()  # the object rests on the palm pad
    hold = gt["record.phase"] == "hold"
    assert gt["tendon_tension"][hold].max() > 0 and gt["tendon_tension"].shape == (n, 13)
    assert (gt["record.flexor_deg"][hold] == 160.0).all()
    summary = json.loads((reference / "summary.json").read_text())
    assert summary["cycles"] == n and summary["blowups"] == 0 and summary["driver_done"]
    assert summary["sim_time"] == pytest.approx(n * 0.08)
    saved = json.loads((reference / "config.json").read_text())
    assert saved["seed"] == 1 and "devrobot_version" in saved
    assert from_dict(GraspSessionConfig, saved["config"]) == SHORT


def test_servo_port_reads_the_ground_truth_servo_angles(reference):
    """A motors sample taken at a control step's last physics step carries exactly the
    sidecar's servo angles of that step (repr floats read back bit for bit)."""
    gt = read_groundtruth(reference)
    data = read_port_dump(find_port_dumps(reference)[PORTS["motors"]]).data
    stamps = np.round(gt["time"] + SHORT.ports.epoch_offset, 6)
    row_of = {t: k for k, t in enumerate(stamps)}
    matched = 0
    for stamp, values in zip(data.stamp, data.values):
        k = row_of.get(round(float(stamp), 6))
        if k is not None:
            np.testing.assert_array_equal(values, gt["servo_deg"][k])
            matched += 1
    assert matched >= 5


class Killed(Exception):
    """The test's stand-in for a kill."""


class DiesAt(ScriptedGrasp):
    def __init__(self, die_at: int) -> None:
        super().__init__("sphere-60", close_cycles=16, hold_cycles=6)
        self.die_at = die_at

    def cycle(self, scene, on_step=None, next_due_step=None) -> dict:
        if self.cycle_index == self.die_at:
            raise Killed(f"killed at cycle {self.die_at}")
        return super().cycle(scene, on_step, next_due_step)


def test_killed_session_resumes_to_the_same_bytes(reference, tmp_path):
    out = tmp_path / "killed"
    with pytest.raises(Killed):
        GraspSession(SHORT, out, DiesAt(23), progress=False).run()
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    resumed_at = checkpoint["step_count"] * SHORT.physics.physics_dt
    assert 1.0 <= resumed_at < 23 * 0.08
    # A real kill can leave a half-written line after the last flush; resume must cut it.
    with open(out / "tendonHand_pressure_o" / "data.log", "ab") as fh:
        fh.write(b"999 1700000002.5 0.0 12")
    summary = GraspSession.resume(out, scripted, progress=False).run()
    assert summary.resumed and summary.cycles == 38 and summary.driver_done
    got, want = every_file(out), every_file(reference)
    assert sorted(got) == sorted(want)
    for name, data in want.items():
        if name.endswith("info.log"):  # the resume's reconnection is logged, nothing else
            event = f"[{SHORT.ports.epoch_offset + resumed_at:.6f}]"
            extra = [ln for ln in data_lines(got[name]) if ln not in data_lines(data)]
            assert len(extra) == 1 and extra[0].startswith(event) and "[connected]" in extra[0]
            assert [ln for ln in data_lines(got[name]) if ln not in extra] == data_lines(data)
        else:
            assert got[name] == data, name


def data_lines(data: bytes) -> list[str]:
    return data.decode().splitlines()


def test_existing_session_is_not_overwritten(reference):
    with pytest.raises(FileExistsError, match="GraspSession.resume"):
        GraspSession(SHORT, reference, scripted(), progress=False)


def test_a_driver_must_follow_the_protocol(tmp_path):
    with pytest.raises(TypeError, match="not a grasp driver"):
        GraspSession(SHORT, tmp_path / "x", object(), progress=False)
    with pytest.raises(ConfigError, match="no pads"):
        GraspSession(
            GraspSessionConfig(morphology=Morphology(disabled_pads=("elbow",))), tmp_path / "y",
            scripted(),
            progress=False,
        )  # fmt: skip
    with pytest.raises(ConfigError, match="whole multiple"):
        GraspSessionConfig(control_dt=0.081)
    assert from_dict(GraspSessionConfig, to_dict(SHORT)) == SHORT


class WithoutRecover:
    """The scripted grasp behind the bare driver protocol (no `recover`)."""

    def __init__(self) -> None:
        self.inner = scripted()

    @property
    def done(self) -> bool:
        return self.inner.done

    def reset(self, scene) -> None:
        self.inner.reset(scene)

    def cycle(self, scene, on_step, next_due_step) -> dict:
        return self.inner.cycle(scene, on_step, next_due_step)

    def state(self) -> dict:
        return self.inner.state()

    def load_state(self, state: dict) -> None:
        self.inner.load_state(state)


@pytest.mark.parametrize("driver", [scripted, WithoutRecover], ids=["recover", "fallback"])
def test_blowup_is_recovered_and_nothing_broken_is_recorded(tmp_path, monkeypatch, driver):
    from devrobot.sim.grasp_scene import GraspScene

    original = GraspScene.is_healthy
    fired = []

    def flaky(self):
        if not fired and self.time > 1.5 and self.object is not None:
            fired.append(self.time)
            # Break the physics for real: the object flies off at 500 m/s.
            self.backend.client.resetBaseVelocity(self.object.body, [0.0, 0.0, 500.0])
            self.step_physics(1)
        return original(self)

    monkeypatch.setattr(GraspScene, "is_healthy", flaky)
    out = tmp_path / "blowup"
    summary = GraspSession(SHORT, out, driver(), progress=False).run()
    assert fired and summary.blowups == 1
    for folder in find_port_dumps(out).values():
        data = read_port_dump(folder).data
        assert data.problems.ok and (np.diff(data.stamp) > 0).all()
    gt = read_groundtruth(out)
    assert (np.diff(gt["step"]) > 0).all()
    pose = gt["object_pose"][gt["object"] != ""]
    assert np.isfinite(pose).all() and (np.abs(pose[:, :3]) < 0.2).all()  # never the flight
    after = gt["time"] > fired[0]
    assert (gt["object"][after] == "").all()  # the recovery took the object away
    if driver is scripted:  # recover(): straight to the release
        assert (gt["record.phase"][after] == "release").all()
