"""Babbling sessions on real physics: determinism, dumps read back exactly, kill + resume gives
the same bytes, blow-ups are recovered without recording garbage, kinematic sessions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from devrobot.config import SessionConfig, replace
from devrobot.icub import SKIN_PARTS, skin_port_name
from devrobot.io.dump_reader import find_port_dumps, read_port_dump
from devrobot.io.dump_writer import DumpSet
from devrobot.io.groundtruth import read_groundtruth
from devrobot.session import BabbleSession

pytestmark = pytest.mark.physics

SHORT = SessionConfig(duration=6.0, seed=7, flush_interval=2.0, snapshot_interval=0.5)


def run(config: SessionConfig, out: Path) -> BabbleSession:
    session = BabbleSession(config, out, progress=False)
    session.run()
    return session


def dump_bytes(out: Path) -> dict[str, bytes]:
    return {
        port: (folder / "data.log").read_bytes() for port, folder in find_port_dumps(out).items()
    }


def groundtruth_arrays(out: Path) -> dict[str, np.ndarray]:
    gt = read_groundtruth(out)
    gt.pop("meta")
    return gt


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "run"
    run(SHORT, out)
    return out


def test_session_writes_seven_ports_sidecar_and_summary(reference):
    ports = find_port_dumps(reference)
    assert sorted(ports) == sorted(
        ["/icubSim/torso/state:o", "/icubSim/left_arm/state:o", "/icubSim/right_arm/state:o"]
        + [skin_port_name(p) for p in SKIN_PARTS]
    )
    for port, folder in ports.items():
        dump = read_port_dump(folder)
        assert dump.data.problems.ok, dump.data.problems.summary()
        assert dump.info.type == "Bottle" and dump.info.stamp == "tx"
        assert [e[2] for e in dump.info.events] == [True, False]  # connected, then disconnected
        width = {"torso": 3, "arm": 16, "hand": 192, "forearm": 384}
        kind = next(k for k in ("torso", "hand", "forearm", "arm") if k in port)
        assert dump.data.values.shape[1] == width[kind]
        # seq counts from 0 without gaps; stamps strictly increase; periods as configured
        np.testing.assert_array_equal(dump.data.seq, np.arange(len(dump.data.seq)))
        periods = np.diff(dump.data.stamp)
        assert (periods > 0).all()
        lo, hi = (0.010, 0.030) if kind in ("torso", "arm") else (0.030, 0.070)
        dt = SHORT.physics.physics_dt
        assert periods.min() >= lo - dt - 1e-6 and periods.max() <= hi + dt + 1e-6
    summary = json.loads((reference / "summary.json").read_text())
    assert summary["sim_time"] == pytest.approx(SHORT.duration)
    gt = read_groundtruth(reference)
    n_steps = round(SHORT.duration / SHORT.control_dt)
    assert len(gt["step"]) == n_steps
    assert gt["motors_deg"].shape == (n_steps, 35)
    assert gt["chips_touched"].shape == (n_steps, 64)


def test_same_seed_same_bytes(reference, tmp_path):
    out = tmp_path / "again"
    run(SHORT, out)
    assert dump_bytes(out) == dump_bytes(reference)
    for key, value in groundtruth_arrays(reference).items():
        np.testing.assert_array_equal(groundtruth_arrays(out)[key], value)


def test_compiled_and_numpy_paths_write_the_same_bytes(tmp_path, monkeypatch):
    """The numba kernels of the dynamic path (skin spread and readout, part pairs, health
    check, encoder reading) and their numpy references record the same dumps and labels."""
    from devrobot.sim import scene as scene_module
    from devrobot.sim import skin as skin_module

    if not (skin_module.HAVE_NUMBA and scene_module.HAVE_NUMBA):
        pytest.skip("numba not installed")
    config = replace(SHORT, duration=4.0, seed=5)  # hands together, left forearm touched
    compiled = run(config, tmp_path / "compiled")
    assert min(compiled.touch_samples[p] for p in ("left_hand", "left_forearm", "right_hand")) > 20
    monkeypatch.setattr(skin_module, "HAVE_NUMBA", False)
    monkeypatch.setattr(scene_module, "HAVE_NUMBA", False)
    reference_run = run(config, tmp_path / "numpy")
    assert not reference_run.scene._one_joint_per_motor  # really the numpy path
    assert dump_bytes(tmp_path / "compiled") == dump_bytes(tmp_path / "numpy")
    a, b = groundtruth_arrays(tmp_path / "compiled"), groundtruth_arrays(tmp_path / "numpy")
    assert a.keys() == b.keys() and a["chips_touched"].any()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_other_seed_other_dumps(reference, tmp_path):
    out = tmp_path / "other"
    run(replace(SHORT, seed=8), out)
    assert dump_bytes(out) != dump_bytes(reference)


def test_dumps_read_back_exactly_the_values_written(tmp_path, monkeypatch):
    written: dict[str, list[tuple[int, float, np.ndarray]]] = {}
    original = DumpSet.write

    def spy(self, port, seq, stamp, values, rx=None):
        written.setdefault(port, []).append((seq, stamp, np.array(values, dtype=float)))
        return original(self, port, seq, stamp, values, rx)

    monkeypatch.setattr(DumpSet, "write", spy)
    out = tmp_path / "run"
    run(replace(SHORT, duration=3.0), out)
    for port, folder in find_port_dumps(out).items():
        data = read_port_dump(folder).data
        seq, stamps, values = zip(*written[port])
        np.testing.assert_array_equal(data.seq, seq)
        np.testing.assert_allclose(data.stamp, stamps, rtol=0, atol=5e-7)  # %.6f stamps
        np.testing.assert_array_equal(data.values, np.vstack(values))  # bit-exact payload


def test_arm_dumps_agree_with_ground_truth(reference):
    """Each arm sample equals the exact motor angles at the control step it was sensed in."""
    gt = read_groundtruth(reference)
    dt = SHORT.physics.physics_dt
    step_of = {int(s): k for k, s in enumerate(gt["step"])}
    data = read_port_dump(find_port_dumps(reference)["/icubSim/left_arm/state:o"]).data
    steps = np.rint((data.stamp - SHORT.ports.epoch_offset) / dt).astype(int)
    matched = 0
    for step, values in zip(steps, data.values):
        if step in step_of:  # sample sensed at a control-step boundary
            np.testing.assert_allclose(values, gt["motors_deg"][step_of[step], 3:19], atol=1e-9)
            matched += 1
    assert matched > 20


def test_killed_session_resumes_to_the_same_bytes(reference, tmp_path, monkeypatch):
    out = tmp_path / "killed"
    session = BabbleSession(SHORT, out, progress=False)
    checkpoints = []
    original = BabbleSession._checkpoint

    def checkpoint_then_die(self):
        original(self)
        checkpoints.append(self.scene.time)
        if self.scene.time > 3.0:
            raise KeyboardInterrupt("killed")

    monkeypatch.setattr(BabbleSession, "_checkpoint", checkpoint_then_die)
    with pytest.raises(KeyboardInterrupt):
        session.run()
    monkeypatch.setattr(BabbleSession, "_checkpoint", original)
    assert checkpoints[-1] == pytest.approx(4.0)
    # A real kill can leave a half-written line after the last flush; resume must cut it.
    skin_log = out / "icubSim_skin_left_hand_comp" / "data.log"
    with open(skin_log, "ab") as fh:
        fh.write(b"999 1700000004.1 0.0 0.0 12")
    resumed = BabbleSession.resume(out, progress=False)
    summary = resumed.run()
    assert summary.resumed and summary.sim_time == pytest.approx(SHORT.duration)
    assert dump_bytes(out) == dump_bytes(reference)
    for key, value in groundtruth_arrays(reference).items():
        np.testing.assert_array_equal(groundtruth_arrays(out)[key], value)


def test_finished_session_can_be_extended(reference, tmp_path):
    out = tmp_path / "extended"
    run(replace(SHORT, duration=4.0), out)
    summary = BabbleSession.resume(out, duration=SHORT.duration, progress=False).run()
    assert summary.sim_time == pytest.approx(SHORT.duration)
    for port, data in dump_bytes(out).items():
        assert data == dump_bytes(reference)[port]


def test_existing_session_is_not_overwritten(reference):
    with pytest.raises(FileExistsError, match="--resume"):
        BabbleSession(SHORT, reference, progress=False)


def test_blowup_is_recovered_and_nothing_broken_is_recorded(tmp_path, monkeypatch):
    from devrobot.sim.scene import Health, SelfTouchScene

    original = SelfTouchScene.check_health
    fired = []

    def flaky(self, *args):
        if not fired and self.time > 2.3:
            fired.append(self.time)
            # Break the physics for real: a joint far out of its limits, moving fast.
            torso = self.torso
            joint = int(torso.joint_ids[torso.joint_names.index("left_elbow")])
            self.backend.client.resetJointState(torso.body, joint, 6.0, targetVelocity=500.0)
            self._state_changed(needs_detection=True)
        return original(self, *args)

    monkeypatch.setattr(SelfTouchScene, "check_health", flaky)
    out = tmp_path / "blowup"
    session = run(replace(SHORT, duration=4.0), out)
    assert fired and session.blowups == 1
    for port, folder in find_port_dumps(out).items():
        data = read_port_dump(folder).data
        assert data.problems.ok
        assert (np.diff(data.stamp) > 0).all()  # time never jumps back in the dump
        if "arm/state" in port:
            assert (np.abs(data.values[:, 3]) < 120).all()  # elbow never recorded at 344 deg
    gt = read_groundtruth(out)
    assert (np.diff(gt["step"]) > 0).all()
    assert Health("x").reason == "x"


def test_a_snapshot_that_keeps_blowing_up_restarts_from_the_rest_pose(tmp_path, monkeypatch):
    from devrobot.session import RESET_AFTER_BLOWUPS
    from devrobot.sim.scene import Health, SelfTouchScene
    from devrobot.sim.torso import rest_motors_deg

    original_health = SelfTouchScene.check_health
    original_teleport = SelfTouchScene.set_configuration
    failures, teleports = [], []
    n_failures = RESET_AFTER_BLOWUPS + 2

    def stuck(self, *args):  # the first checks after 2.3 s all fail, whatever the new move
        if self.time > 2.3 and len(failures) < n_failures:
            failures.append(self.time)
            return Health("stuck at a joint limit")
        return original_health(self, *args)

    def teleport(self, motor_deg):
        teleports.append((len(failures), np.array(motor_deg)))
        return original_teleport(self, motor_deg)

    monkeypatch.setattr(SelfTouchScene, "check_health", stuck)
    monkeypatch.setattr(SelfTouchScene, "set_configuration", teleport)
    session = run(replace(SHORT, duration=4.0), tmp_path / "stuck")
    assert session.blowups == n_failures
    # from the RESET_AFTER_BLOWUPS-th failure of one snapshot on, each restarts at rest
    assert [k for k, _ in teleports] == list(range(RESET_AFTER_BLOWUPS, n_failures + 1))
    for _, motors in teleports:
        np.testing.assert_allclose(motors, rest_motors_deg(SHORT.torso))
    gt = read_groundtruth(tmp_path / "stuck")
    assert gt["time"][-1] > 3.9 and (np.diff(gt["step"]) > 0).all()


def test_kinematic_session_labels_match_skin(tmp_path):
    out = tmp_path / "kin"
    config = SessionConfig(mode="kinematic", samples=300, seed=2)
    session = run(config, out)
    assert session.configurations == 300
    gt = read_groundtruth(out)
    assert len(gt["step"]) == 300
    ports = find_port_dumps(out)
    touched_any = np.zeros(300, dtype=bool)
    for p_index, part in enumerate(SKIN_PARTS):
        values = read_port_dump(ports[skin_port_name(part)]).data.values
        offset = 0 if p_index == 0 else [9, 32, 41][p_index - 1]
        n = 9 if "hand" in part else 23
        label = gt["chips_touched"][:, offset : offset + n].any(axis=1)
        np.testing.assert_array_equal(values.any(axis=1), label)  # skin says touch <=> label
        touched_any |= label
    assert 0.05 < touched_any.mean() < 0.95  # both touch and no-touch samples
    # all ports carry the same synchronized stamps in kinematic mode
    stamps = [read_port_dump(f).data.stamp for f in ports.values()]
    for s in stamps[1:]:
        np.testing.assert_array_equal(s, stamps[0])


@pytest.mark.parametrize("hand_joints", ["none", "spread"])
def test_kinematic_labels_are_what_a_replay_feels(tmp_path, hand_joints):
    """Every recorded configuration, replayed alone in a fresh scene, feels the same chips as
    its label (the label agreement of the experiment's kinematic datasets), with the finger
    spread articulated too; the summary says configurations, not simulated seconds."""
    from devrobot.config import TorsoConfig
    from devrobot.sim.replay import replay_labels

    config = SessionConfig(
        mode="kinematic", samples=200, seed=3, torso=TorsoConfig(hand_joints=hand_joints)
    )
    session = BabbleSession(config, tmp_path / "kin", progress=False)
    summary = session.run()
    gt = read_groundtruth(tmp_path / "kin")
    replay = replay_labels(gt["motors_deg"][:, 3:35], gt["chips_touched"], torso=config.torso)
    assert 0.05 < replay.label_touch.mean() < 0.95
    np.testing.assert_array_equal(replay.replay_chips, replay.label_chips)
    line = summary.line()
    assert "200 configurations" in line and "virtual port time" in line
    assert "simulated" not in line
    assert summary.sim_time == pytest.approx(200 * 0.05)  # the SessionSummary keys stay


def test_quiet_skin_reads_nothing(tmp_path):
    """Where no contact is within the skin's margin the kinematic session skips the readout:
    the skin would read all zeros there, and draw no noise."""
    from devrobot.config import KinematicConfig, PhysicsConfig, RandomStepConfig
    from devrobot.control.kinematic import KinematicSampler
    from devrobot.sim.scene import SelfTouchScene

    scene = SelfTouchScene(PhysicsConfig(contact_breaking_threshold=0.08))
    try:
        sampler = KinematicSampler(
            scene, KinematicConfig(), RandomStepConfig(), np.random.default_rng(4)
        )
        sampler.reset()
        quiet = 0
        for _ in range(150):
            sampler.next_sample()
            if scene.skin_is_quiet():
                quiet += 1
                noise = scene.skin.rng.bit_generator.state
                reading = scene.read_skin()
                assert not any(v.any() for v in reading.ports.values())
                assert not any(v.any() for v in reading.chips_touched.values())
                assert not reading.touched_part_pairs
                assert scene.skin.rng.bit_generator.state == noise
        assert 30 < quiet < 150
    finally:
        scene.close()


def test_kinematic_session_resumes_identically(tmp_path, monkeypatch):
    import devrobot.session as session_module

    config = SessionConfig(mode="kinematic", samples=120, seed=4)
    monkeypatch.setattr(session_module, "KINEMATIC_FLUSH_EVERY", 50)
    ref = tmp_path / "ref"
    run(config, ref)
    out = tmp_path / "killed"
    session = BabbleSession(config, out, progress=False)
    original = BabbleSession._checkpoint

    def die_after_100(self):
        original(self)
        if self.configurations >= 100:
            raise KeyboardInterrupt

    monkeypatch.setattr(BabbleSession, "_checkpoint", die_after_100)
    with pytest.raises(KeyboardInterrupt):
        session.run()
    monkeypatch.setattr(BabbleSession, "_checkpoint", original)
    BabbleSession.resume(out, progress=False).run()
    assert dump_bytes(out) == dump_bytes(ref)


@pytest.mark.slow
def test_ten_minute_session_touches_all_four_parts(tmp_path):
    session = run(SessionConfig(duration=600.0, seed=1), tmp_path / "long")
    counts = session.touch_samples
    assert all(counts[part] > 0 for part in SKIN_PARTS), counts
    assert session.blowups == 0
