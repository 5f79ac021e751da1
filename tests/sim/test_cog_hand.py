"""Cog's hand (seed 002 ch. 3) in real physics: the model and its URDF, the coupled-cable
sequence of section 3.1.1, the FSRs' 20 g threshold, strips (eq. 3.21), compliant objects."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.cog_trials import curl_features, hardness_trial
from devrobot.sim.cog_scene import COG_OBJECTS, CogScene, compliance_class, fsr_counts
from devrobot.sim.hands import cog
from devrobot.sim.hands.builder import HANDS, hand_model, hand_urdf, urdf_file
from devrobot.sim.objects import COG_LIBRARY, object_spec


def test_committed_urdf_is_the_generated_one():
    assert "cog" in HANDS
    assert urdf_file("cog").read_text() == hand_urdf(hand_model("cog")), (
        "urdf/cog_hand.urdf is stale; run `python -m devrobot.sim.hands.builder`"
    )


def test_four_motors_seven_joints_one_cable_per_finger_and_the_sensors():
    m = cog.build_cog()
    assert m.servo_names == list(cog.MOTORS) == ["thumb", "index", "middle", "ring"]
    assert len(m.tendon_joints) == 7 and len(m.tendons) == 4
    for finger in cog.FINGERS:  # ONE cable over both joints of each finger
        (cable,) = [t for t in m.tendons if t.servo == finger]
        assert [r.joint for r in cable.route] == [f"{finger}_proximal", f"{finger}_distal"]
        assert m.joint(f"{finger}_proximal").limits_deg == (-5.0, 95.0)
        assert m.joint(f"{finger}_distal").limits_deg == (-10.0, 90.0)
    assert len(cog.FSR_NAMES) == 15  # 2 per phalange x 6, 2 thumb, palm
    assert [p for p in m.pad_names if p.startswith("strip")] == [f"strip{k}" for k in range(4)]
    assert cog.coupling_margin(m) > 1.0  # N: the distal preload outlasts the proximal spring


def test_fsr_reads_nothing_below_20_grams():
    full = np.full(4, cog.FSR_FULL_SCALE_N)
    counts = fsr_counts(np.array([0.0, 0.19, 0.197, 5.0]), full)
    assert counts[0] == 0 and counts[1] == 0
    assert counts[2] > 0 and 0 < counts[3] <= 255


def test_free_finger_closes_proximal_first_then_distal():
    """No object: the cable turns the proximal joint to its stop before the distal moves."""
    with CogScene() as s:
        s.set_targets([0, 0, 0, 0])
        angles = []

        def ramp(sc):
            sc.set_targets([0, 0, min(255.0, 255.0 * sc.time / 3.0), 0])
            angles.append(sc.joint_deg()[2:4].copy())

        s.run(4.0, ramp)
    angles = np.array(angles)
    moving_distal = np.flatnonzero(angles[:, 1] > 0.0)  # it rests at its -10 deg stop
    assert len(moving_distal)
    assert angles[moving_distal[0], 0] > 90.0  # the proximal was (nearly) at its 95 deg stop
    assert angles[-1, 1] > 60.0  # and the distal closed after it


def test_proximal_stops_at_contact_and_the_distal_continues():
    """The 3.1.1 sequence against a hard object: once the proximal phalanx touches it, the
    proximal joint stops and the cable closes the distal joint."""
    with CogScene() as s:
        s.place_object("cog-8", (0.095, 0.0, 0.042))
        prox_link = s.hand.link_index["middle_proximal"]
        rows = []

        def ramp(sc):
            sc.set_targets([0, 0, min(255.0, 255.0 * sc.time / 3.0), 0])
            pts = sc.backend.client.getContactPoints(bodyA=sc.hand.body, bodyB=sc.object_body)
            rows.append((*sc.joint_deg()[2:4], any(p[3] == prox_link for p in pts)))

        s.run(4.0, ramp)
    rows = np.array(rows)
    touch = int(np.flatnonzero(rows[:, 2] > 0)[0])
    prox_at_touch, dist_at_touch = rows[touch, 0], rows[touch, 1]
    assert prox_at_touch < 80.0  # it met the object well before its stop
    assert rows[touch:, 0].max() < prox_at_touch + 8.0  # proximal stopped
    assert rows[-1, 1] > dist_at_touch + 30.0  # distal went on


def test_strip_gives_the_barycentric_position_along_the_palm():
    """An object pressed on the palm near the wrist end reads low, near the knuckles high."""
    out = []
    for x in (0.055, 0.085):  # clear of the thumb (at the wrist end)
        with CogScene() as s:
            s.place_object("cog-8", (x, 0.0, cog.PALM_HALF_THICKNESS + 0.025 - 0.0003))
            s.run(0.1)
            out.append(s.strip_positions())
    low, high = out
    touched = (low > 0) & (high > 0)
    assert touched.any()
    assert (low[touched] < high[touched]).all()
    expect = 1 + 254 * (0.085 - 0.004) / (cog.PALM_LENGTH - 0.008)
    assert abs(high[touched].mean() - expect) < 25


def test_compliance_classes_and_library():
    assert [compliance_class(f"cog-{k}") for k in range(1, 9)] == [0, 1, 1, 2, 3, 3, 4, 5]
    stiffness = [object_spec(f"cog-{k}").contact_stiffness for k in range(1, 9)]
    assert stiffness == sorted(stiffness)
    sizes = {object_spec(n).size for n in COG_OBJECTS if n.startswith("cog")}
    assert sizes == {(0.050, 0.110)}  # equal size
    assert set(COG_OBJECTS) == set(COG_LIBRARY)


@pytest.fixture(scope="module")
def curls() -> dict:
    """One hardness curl (3 s fold at full motor strength, object held) per class probe."""
    return {name: hardness_trial(name, 0) for name in ("cog-1", "cog-2", "cog-4", "cog-8")}


def test_travel_after_contact_grows_with_compliance(curls):
    """Section 4.2.1: the object's compliance lets the finger go on moving after the contact
    (eq. 4.6's non-constant phase): the finger's final pot reading, and so its travel after
    the contact, falls monotonically from the soft foam rubber (cog-2) through the medium one
    (cog-4) to wood (cog-8), and the soft one keeps moving for longer (Δt)."""
    pot = {n: int(t.columns["pot:middle"].max()) for n, t in curls.items()}
    assert pot["cog-2"] >= pot["cog-4"] + 5 and pot["cog-4"] >= pot["cog-8"] + 3
    (dt_soft, _), (dt_hard, _) = curl_features(curls["cog-2"]), curl_features(curls["cog-8"])
    assert dt_soft >= dt_hard + 2
    assert not any(t.slip.any() for t in curls.values())  # held: nothing slips


def test_spongy_object_reads_like_a_hard_one_in_dt_but_with_more_force(curls):
    """Section 4.2.1: the FSRs are blind below 20 g, so the very spongy object (cog-1) is felt
    only once squashed onto its core -- its Δt is no longer than a hard object's -- while the
    squashed sponge pushes over the whole FSR and the hard one along a line: a clearly higher
    7-bit max force."""
    dt_sponge, f_sponge = curl_features(curls["cog-1"])
    dt_hard, f_hard = curl_features(curls["cog-8"])
    assert dt_sponge <= dt_hard
    assert f_sponge >= f_hard + 15
    assert curls["cog-1"].columns["pot:middle"].max() > curls["cog-8"].columns["pot:middle"].max()


def test_fsr_film_reads_a_spread_load_higher_than_a_line_contact():
    """The FSR layer: the same force over a squashed sponge's wide footprint reads more than
    over a hard cylinder's line contact (the film saturates locally), never more than the
    force itself; the low-pass settles to a held contact's reading within a sample."""
    with CogScene() as s:
        s.place_object("cog-4", (0.095, 0.0, 0.042))
        force = np.full(15, 2.0)
        line = s.fsr_effective_force(force, np.full(15, 2e-5))  # 0.02 mm: a hard object
        spread = s.fsr_effective_force(force, np.full(15, 0.010))  # 10 mm into a sponge
        assert (line[:14] < 0.6 * spread[:14]).all()  # the phalanges and the thumb
        assert (spread <= force).all() and (line > 0).all() and line[14] > line[0]  # wide palm
        a = s._fsr_alpha
        assert 1 - (1 - a) ** 14 > 0.9  # 14 control steps = one 0.14 s sample
