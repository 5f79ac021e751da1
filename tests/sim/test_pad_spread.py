"""The sensor plates' elastic cover (`HandModel.pad_spread_m`, `Hand.pad_forces`): each contact
point's normal force spread over the pads of its link with Gaussian weights of its distance to
each pad, the plate's total force conserved; sigma 0 is the pad-box sum of before. Synthetic
contact points on the Lucs hand's sensor plates (no physics step: the links' frames only)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from devrobot.sim.backend import Backend
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.hands.hand import Hand, quaternion_matrices
from devrobot.sim.hands.lucs import PAD_SPREAD

SIGMA = 0.010  # m


@pytest.fixture(scope="module")
def hands():
    """The Lucs hand without the cover (sigma 0) and with it, in one world, apart."""
    backend = Backend()
    model = hand_model("lucs")
    bare = Hand(backend, dataclasses.replace(model, pad_spread_m=0.0), (0.0, 0.0, 0.5))
    covered = Hand(backend, dataclasses.replace(model, pad_spread_m=SIGMA), (1.0, 0.0, 0.5))
    yield bare, covered
    backend.close()


def to_world(hand: Hand, link: int, local: np.ndarray) -> np.ndarray:
    state = hand.backend.client.getLinkState(hand.body, link)
    rot = np.asarray(hand.backend.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    return np.asarray(state[4]) + rot @ local


def press(hand: Hand, pad: int, offset=(0.0, 0.0, 0.0), force: float = 2.0):
    """One contact point at pad `pad`'s centre (+ `offset`, m, link frame)."""
    link = int(hand._pad_link[pad])
    where = to_world(hand, link, hand._pad_centre[pad] + np.asarray(offset))
    return (link, where, force, 99)


def reference(hand: Hand, points) -> np.ndarray:
    """Sigma 0 as first written: per pad, the forces of the points inside its grown box."""
    forces = np.zeros(len(hand.model.pads))
    for link, where, force, _ in points:
        state = hand.backend.client.getLinkState(hand.body, link)
        rot = np.asarray(hand.backend.client.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        local = (where - np.asarray(state[4])) @ rot
        for k in np.flatnonzero(hand._pad_link == link):
            if (np.abs(local - hand._pad_centre[k]) <= hand._pad_half[k]).all():
                forces[k] += force
    return forces


def random_points(hand: Hand, rng, n: int):
    pads = rng.integers(0, len(hand.model.pads), n)
    return [
        press(hand, int(k), rng.uniform(-0.012, 0.012, 3) * (0.2, 1.0, 1.0), rng.uniform(0.1, 9))
        for k in pads
    ]


def test_sigma_zero_is_the_pad_box_sum(hands):
    bare, _ = hands
    rng = np.random.default_rng(3)
    for n in (1, 5, 20, 60):  # also more points on one link than numpy sums sequentially
        points = random_points(bare, rng, n)
        assert np.allclose(bare.pad_forces(points), reference(bare, points), rtol=0, atol=1e-12)
    assert not bare.pad_forces([]).any()


def test_spread_conserves_each_plate_force(hands):
    _, covered = hands
    rng = np.random.default_rng(4)
    points = random_points(covered, rng, 30)
    forces = covered.pad_forces(points)
    on_plate = reference(covered, points) > 0  # a pad box holds the point: it presses the plate
    assert on_plate.any()
    for link, idx in covered._pads_of_link.items():
        pressed = sum(
            f
            for (lk, w, f, _) in points
            if lk == link and reference(covered, [(lk, w, f, 0)]).any()
        )
        assert forces[idx].sum() == pytest.approx(pressed, rel=1e-12, abs=1e-12)
    assert (forces >= 0).all()


def test_spread_lights_the_neighbours_not_the_far_pads(hands):
    bare, covered = hands
    model = covered.model
    names = model.pad_names
    pad = names.index("f0_proximal_0")  # row 0 (at the joint), column -y of finger 0's plate
    forces = covered.pad_forces([press(covered, pad)])
    assert forces.sum() == pytest.approx(2.0)
    assert forces.argmax() == pad
    for neighbour in ("f0_proximal_1", "f0_proximal_2"):  # its row mate, the next row
        assert forces[names.index(neighbour)] > 0.5 * forces[pad]
    rows = [forces[names.index(f"f0_proximal_{2 * r}")] for r in range(4)]
    assert rows[0] > rows[1] > rows[2] > rows[3]  # graded with the distance
    assert forces[names.index("f0_proximal_7")] < 0.01 * forces[pad]  # the plate's far end
    other = [k for k, p in enumerate(model.pads) if p.link != "f0_proximal"]
    assert not forces[other].any()  # other segments' plates feel nothing
    bare_forces = bare.pad_forces([press(bare, pad)])  # without the cover: the pad alone
    assert bare_forces[pad] == 2.0 and np.count_nonzero(bare_forces) == 1


def test_a_point_off_the_plate_presses_nothing(hands):
    _, covered = hands
    pad = covered.model.pad_names.index("f1_distal_0")
    # the segment's back face (+x, the plate is on -x): 12 mm behind the pad
    assert not covered.pad_forces([press(covered, pad, (0.012, 0.0, 0.0))]).any()


def test_the_lucs_hand_has_the_cover_and_a_negative_sigma_is_refused():
    model = hand_model("lucs")
    assert model.pad_spread_m == PAD_SPREAD > 0
    assert hand_model("tendon13").pad_spread_m == 0.0
    with pytest.raises(ValueError, match="pad_spread_m"):
        dataclasses.replace(model, pad_spread_m=-0.001)


def test_quaternion_matrices_are_pybullets(hands):
    bare, _ = hands
    rng = np.random.default_rng(5)
    quat = rng.normal(size=(20, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    c = bare.backend.client
    expected = np.array([np.reshape(c.getMatrixFromQuaternion(q.tolist()), (3, 3)) for q in quat])
    assert np.allclose(quaternion_matrices(quat), expected, rtol=0, atol=1e-14)
