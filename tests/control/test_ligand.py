"""Ligand-receptor controller (seed 004): affinity, growth by receptor matching, eq. 5 firing,
value system and learning, genome and checkpoints, and a closed loop with a surrogate hand.

The surrogate hand (this file only) has 5 fingers with a servo position c in [0, 1] per finger
(0 open, 1 closed), moved by `SERVO_STEP` per cycle by `finger_commands`. While the object lies
on the hand it presses the palm (1.0), blocks every finger at flexion 0.6 and gives fingertip
pressure `GAIN * (c - 0.6)` (the elastic tendon pushes harder as the servo goes on), half of it
on the middle-of-finger sensor; bend = flexion; the back of the hand is never touched (0).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from devrobot.control.ligand import (
    SENSOR_NAMES,
    LigandReceptorNetwork,
    NetworkSpec,
    affinity,
    binding,
    default_spec,
    finger_commands,
    finger_pressure,
    gene_bounds,
    gene_names,
    receptor_match,
    spec_from_dict,
    spec_from_vector,
    spec_to_dict,
    spec_to_vector,
)
from devrobot.rng import make_rngs

CONTACT = 0.6
GAIN = 2.5
SERVO_STEP = 0.2
REMOVAL = 160
CYCLES = 260
SEEDS = range(10)


class SurrogateHand:
    def __init__(self) -> None:
        self.servo = np.zeros(5)
        self.object_present = False

    def sensor_field(self) -> np.ndarray:
        x = np.zeros(16)
        if self.object_present:
            pressure = np.minimum(GAIN * np.clip(self.servo - CONTACT, 0.0, None), 1.0)
            x[0] = 1.0
            x[1:6] = pressure
            x[6:10] = 0.5 * pressure[1:]
            x[10:15] = np.minimum(self.servo, CONTACT)
        else:
            x[10:15] = self.servo
        x[15] = 0.0  # mean back-of-hand pressure
        return x

    def fingers_pressing(self) -> np.ndarray:
        return self.object_present & (self.servo > CONTACT)

    def apply(self, activities: np.ndarray) -> None:
        self.servo = np.clip(self.servo + SERVO_STEP * finger_commands(activities), 0.0, 1.0)


def make_network(seed: int, **changes) -> LigandReceptorNetwork:
    spec = replace(default_spec(seed), **changes) if changes else default_spec(seed)
    return LigandReceptorNetwork(spec, make_rngs(seed)["controller"])


def grasp_experiment(seed: int, **changes) -> dict:
    """Fig. 4/8: object placed at cycle 0, removed at REMOVAL; per-cycle shares and servos."""
    net = make_network(seed, **changes)
    hand = SurrogateHand()
    hand.object_present = True
    random_share, self_share, servo, pressing = [], [], [], []
    for t in range(CYCLES):
        if t == REMOVAL:
            hand.object_present = False
        if t == REMOVAL - 1:
            pressing = hand.fingers_pressing().copy()
        hand.apply(net.step(hand.sensor_field()))
        random_share.append(net.fired_random / net.n_motor)
        self_share.append(net.fired_self / net.n_motor)
        servo.append(hand.servo.copy())
    return {
        "random": np.array(random_share),
        "self": np.array(self_share),
        "servo": np.array(servo),
        "pressing_before_removal": pressing,
    }


# --- eq. 4 and growth by receptor matching -------------------------------------------------
def test_affinity_formula():
    assert affinity(3.0, 3.0, 7.0) == pytest.approx(1.0)
    assert affinity(0.0, 1.0, 2.0) == pytest.approx(math.exp(-2.0))
    assert affinity(1.0, 0.5, 4.0) == pytest.approx(math.exp(-1.0))
    assert affinity(0.2, 1.7, 3.0) == pytest.approx(affinity(1.7, 0.2, 3.0))
    # higher alpha: the shapes must be more alike for the same affinity
    assert affinity(0.0, 0.3, 20.0) < affinity(0.0, 0.3, 2.0)
    grid = affinity(np.arange(3)[:, None], np.arange(4)[None, :], 1.0)
    assert grid.shape == (3, 4)
    assert grid[2, 0] == pytest.approx(math.exp(-4.0))


def test_receptor_match_is_any_slot_pair_above_threshold():
    rng = np.random.Generator(np.random.PCG64(3))
    a = rng.uniform(0, 5, size=(7, 3))
    b = rng.uniform(0, 5, size=(9, 2))
    alpha, thr = 4.0, 0.6
    got = receptor_match(a, b, alpha, thr)
    for i in range(7):
        for j in range(9):
            best = max(math.exp(-alpha * (x - y) ** 2) for x in a[i] for y in b[j])
            assert got[i, j] == (best >= thr)
    lig = binding(a, 2.5, alpha, thr)
    for i in range(7):
        assert lig[i] == (max(math.exp(-alpha * (x - 2.5) ** 2) for x in a[i]) >= thr)


def test_masks_exist_only_where_receptors_match():
    spec = default_spec(0)
    net = LigandReceptorNetwork(spec, make_rngs(0)["controller"])
    a, t = spec.affinity_alpha, spec.affinity_threshold
    expect_sh = receptor_match(spec.hidden_receptors, spec.sensor_receptors, a, t)
    expect_hm = receptor_match(spec.motor_receptors, spec.hidden_receptors, a, t)
    expect_ma = receptor_match(spec.activity_receptors, spec.motor_receptors, a, t)
    np.testing.assert_array_equal(net.mask_sensor_hidden, expect_sh)
    np.testing.assert_array_equal(net.mask_hidden_motor, expect_hm)
    np.testing.assert_array_equal(net.mask_motor_activity, expect_ma)
    for w, mask in (
        (net.weights_sensor_hidden, net.mask_sensor_hidden),
        (net.weights_hidden_motor, net.mask_hidden_motor),
        (net.weights_motor_activity, net.mask_motor_activity),
    ):
        assert np.all(w[~mask] == 0.0)
        assert np.all(w[mask] != 0.0)
    # the hand-designed layout: contact rows 0-4 read finger f's tip and middle sensors
    tips, mids = (1, 2, 3, 4, 5), (None, 6, 7, 8, 9)
    for f in range(5):
        row = net.mask_sensor_hidden[8 * f : 8 * f + 8]
        expected = {tips[f]} | ({mids[f]} if mids[f] is not None else set())
        for unit in row:
            assert set(np.flatnonzero(unit)) == expected
    assert net.mask_hidden_motor[:, :40].all() and not net.mask_hidden_motor[:, 40:].any()
    assert (net.mask_motor_activity.sum(axis=0) == 1).all()  # each motor neuron: one activity
    assert [int(np.flatnonzero(net.mask_motor_activity[:, m])[0]) for m in range(64)] == [
        m % 10 for m in range(64)
    ]
    np.testing.assert_array_equal(net.activity_binds_rest, np.arange(10) % 2 == 0)
    assert net.motor_binds_explore.all() and net.motor_binds_rest.all()
    np.testing.assert_array_equal(
        net.motor_binds_finger, (np.arange(64) % 10 // 2)[:, None] == np.arange(5)[None, :]
    )


def test_disjoint_receptors_give_no_connections():
    base = default_spec()
    spec = replace(
        base,
        sensor_receptors=[[1.0]] * 16,
        hidden_receptors=[[5.0, 5.0]] * 64,
        motor_receptors=[[10.0] * 5] * 64,
        activity_receptors=[[15.0, 15.0]] * 10,
    )
    net = LigandReceptorNetwork(spec, make_rngs(1)["controller"])
    for mask in (net.mask_sensor_hidden, net.mask_hidden_motor, net.mask_motor_activity):
        assert not mask.any()
    hand = SurrogateHand()
    hand.object_present = True
    hand.servo[:] = 0.9
    for _ in range(20):
        out = net.step(hand.sensor_field())
        assert not out.any()  # no motor neuron reaches any activity
    assert not net.weights_hidden_motor.any()


# --- eq. 5 and the value system -------------------------------------------------------------
@pytest.mark.parametrize("theta2", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("palm", [True, False])
def test_random_share_is_theta2_without_learning(theta2, palm):
    net = make_network(4, theta2=theta2, learning_rate=0.0)
    rng = np.random.Generator(np.random.PCG64(11))
    cycles, fired = 600, 0
    for _ in range(cycles):
        net.step(rng.random(16), palm_pressed=palm, finger_pressure_change=rng.normal(0, 1, 5))
        assert net.fired_self == 0  # init weights ~0.0002: sigma ~ 0.5 < theta1
        fired += net.fired_random
    n = cycles * net.n_motor
    tolerance = 5 * math.sqrt(theta2 * (1 - theta2) / n)  # binomial, 5 sigma
    assert abs(fired / n - theta2) < tolerance


def test_eq5_self_firing_and_hidden_activity():
    net = make_network(3, learning_rate=0.0)
    spec = net.spec
    state = net.state()
    rng = np.random.Generator(np.random.PCG64(5))
    w = rng.uniform(-0.04, 0.05, size=net.mask_hidden_motor.shape) * net.mask_hidden_motor
    state["weights_hidden_motor"] = w.tolist()
    net.load_state(state)
    field = touching_field(0.8)
    fired_self = []
    for _ in range(20):
        out = net.step(field, palm_pressed=True, finger_pressure_change=np.zeros(5))
        ws = net.weights_sensor_hidden
        u = (ws @ field) / np.abs(ws).sum(axis=1)
        h = 1 / (1 + np.exp(-spec.hidden_slope * (u - spec.hidden_threshold)))
        np.testing.assert_allclose(net.hidden_activity, h, rtol=1e-12)
        sigma = 1 / (1 + np.exp(-spec.sigmoid_slope * (w @ h)))  # eq. 5
        np.testing.assert_allclose(net.motor_sigma, sigma, rtol=1e-12)
        self_fire = sigma >= spec.theta1
        assert net.fired_self == self_fire.sum()
        assert np.all(net.last_motor_output[self_fire] == 1.0)
        fired_self.append(net.fired_self)
        share = net.weights_motor_activity @ net.last_motor_output
        share /= np.abs(net.weights_motor_activity).sum(axis=1)
        np.testing.assert_array_equal(out, (share >= spec.activity_threshold).astype(float))
    assert 5 < np.mean(fired_self) < 59  # sigma straddles theta1
    assert (spec.theta1 <= net.motor_sigma).any() and (net.motor_sigma < spec.theta1 + 0.2).any()
    # with no input at all nothing fires by itself, whatever the learned weights
    net.step(np.zeros(16), palm_pressed=False, finger_pressure_change=np.zeros(5))
    assert net.fired_self == 0 and np.all(net.hidden_activity < 0.003)


def test_random_firing_needs_the_released_ligand():
    spec = default_spec()
    motor = [list(r) for r in spec.motor_receptors]
    for r in motor:
        r[3] = r[2]  # drop the explore receptor: only the rest ligand allows random firing
    net = LigandReceptorNetwork(replace(spec, motor_receptors=motor), make_rngs(2)["controller"])
    field = np.zeros(16)
    for _ in range(50):
        net.step(field, palm_pressed=True, finger_pressure_change=np.zeros(5))
        assert net.fired_random == 0
    counts = []
    for _ in range(50):
        net.step(field, palm_pressed=False, finger_pressure_change=np.zeros(5))
        counts.append(net.fired_random)
    assert 20 < np.mean(counts) < 44


def test_nothing_on_the_palm_silences_contraction():
    net = make_network(5)
    field = np.zeros(16)
    field[10:15] = 0.8  # fingers bent, nothing on the palm
    extend = []
    for _ in range(200):
        out = net.step(field)
        assert not out[0::2].any()
        assert np.all(finger_commands(out) <= 0)  # a finger can only open or hold
        extend.append(out[1::2])
    assert np.mean(extend) > 0.4  # random motor firing still drives the extensors


def touching_field(servo: float = 0.9) -> np.ndarray:
    hand = SurrogateHand()
    hand.object_present = True
    hand.servo[:] = servo
    return hand.sensor_field()


@pytest.mark.parametrize("sign", [+1, -1])
def test_reward_raises_and_punish_lowers_exactly_the_active_matching_weights(sign):
    net = make_network(6, learning_rate=0.05, punish_ratio=0.5)
    field = touching_field()
    net.step(field, palm_pressed=True, finger_pressure_change=np.zeros(5))  # no signal
    active = net.last_motor_output.astype(bool)
    assert 0 < active.sum() < net.n_motor
    before = net.weights_hidden_motor
    finger = 2
    change = np.zeros(5)
    change[finger] = 0.3 * sign
    net.step(field, palm_pressed=True, finger_pressure_change=change)
    delta = net.weights_hidden_motor - before
    h = net.hidden_activity
    binds = net.motor_binds_finger[:, finger]
    rate = 0.05 if sign > 0 else -0.05 * 0.5
    expected = rate * np.outer(active & binds, h) * net.mask_hidden_motor  # Fig. 9
    np.testing.assert_allclose(delta, expected, rtol=1e-12, atol=1e-15)
    changed = delta != 0
    rows = np.flatnonzero(changed.any(axis=1))
    assert rows.size > 0 and set(rows) <= set(np.flatnonzero(active & binds))
    assert not changed[:, ~(h > 0)].any() and not changed[~net.mask_hidden_motor].any()
    assert np.all(np.sign(delta[changed]) == sign)
    np.testing.assert_array_equal(net.finger_signals, np.sign(change).astype(int))


def test_change_below_threshold_releases_nothing():
    net = make_network(6)
    field = touching_field()
    net.step(field, palm_pressed=True, finger_pressure_change=np.zeros(5))
    before = net.weights_hidden_motor
    small = np.full(5, 0.9 * net.spec.pressure_change_threshold)
    net.step(field, palm_pressed=True, finger_pressure_change=small)
    np.testing.assert_array_equal(net.weights_hidden_motor, before)
    assert not net.finger_signals.any()


def test_pressure_memory_of_previous_readings():
    net = make_network(0, pressure_memory=0.75)
    np.testing.assert_array_equal(net.pressure_change(np.ones(5)), np.zeros(5))
    np.testing.assert_allclose(net.pressure_change(np.full(5, 2.0)), np.ones(5))  # 2 - 1
    # b = 0.75 * 1 + 0.25 * 2 = 1.25
    np.testing.assert_allclose(net.pressure_change(np.full(5, 2.0)), np.full(5, 0.75))
    literal = make_network(0, pressure_memory=0.0)
    literal.pressure_change(np.zeros(5))
    literal.pressure_change(np.full(5, 0.5))
    np.testing.assert_allclose(literal.pressure_change(np.full(5, 0.5)), np.zeros(5))


def test_weights_stay_in_bounds():
    net = make_network(7, weight_sigma=3.0, learning_rate=0.2, punish_ratio=2.0)
    for w in (net.weights_sensor_hidden, net.weights_hidden_motor, net.weights_motor_activity):
        assert np.abs(w).max() <= 1.0
    assert np.abs(net.weights_hidden_motor).max() == 1.0  # sigma 3: the clip did act
    rng = np.random.Generator(np.random.PCG64(8))
    for _ in range(300):
        field = rng.random(16)
        net.step(
            field, palm_pressed=bool(rng.random() < 0.5), finger_pressure_change=rng.normal(0, 1, 5)
        )
        w = net.weights_hidden_motor
        assert np.abs(w).max() <= 1.0
        assert np.all(w[~net.mask_hidden_motor] == 0.0)


# --- closed loop with the surrogate hand (Fig. 4 and Fig. 8) -------------------------------
def test_surrogate_grasp_reproduces_fig8():
    runs = [grasp_experiment(seed) for seed in SEEDS]
    start = np.array([r["random"][:10].mean() for r in runs])
    before = np.array([r["random"][REMOVAL - 20 : REMOVAL].mean() for r in runs])
    self_before = np.array([r["self"][REMOVAL - 20 : REMOVAL].mean() for r in runs])
    after = np.array([r["random"][REMOVAL + 40 :].mean() for r in runs])
    pressing = np.array([r["pressing_before_removal"] for r in runs])
    # exploration starts with ~theta2 = 50 % of the motor neurons firing randomly
    assert np.all(np.abs(start - 0.5) < 0.1), start
    # the random share falls below 10 % before removal (9 of 10 seeds; a finger can miss)
    assert (before < 0.10).sum() >= 9 and before.mean() < 0.05, before
    assert (self_before > 0.8).sum() >= 9, self_before
    # ...and rises back to ~theta2 once the object is gone
    assert np.all(np.abs(after - 0.5) < 0.1), after
    # fingers closed on the object and pressing it when it is taken away
    assert pressing.sum() >= 48 and pressing.all(axis=1).sum() >= 9, pressing
    # the hand returns to the open pose and stays open
    for r in runs:
        assert np.all(r["servo"][REMOVAL + 40 :] == 0.0)


def test_without_pressure_memory_the_hold_keeps_exploring():
    """The design choice behind Fig. 8: with the literal previous-reading comparison the hold
    stops the reward at once and many neurons are never rewarded, so exploration stays high."""
    before = [
        grasp_experiment(seed, pressure_memory=0.0)["random"][REMOVAL - 20 : REMOVAL].mean()
        for seed in range(4)
    ]
    assert np.mean(before) > 0.10


# --- reproducibility and checkpoints --------------------------------------------------------
def run_cycles(net: LigandReceptorNetwork, hand: SurrogateHand, n: int) -> list:
    outputs = []
    for _ in range(n):
        out = net.step(hand.sensor_field())
        hand.apply(out)
        outputs.append((out.copy(), net.fired_random, net.fired_self))
    return outputs


def test_same_seed_same_outputs():
    def run(seed):
        hand = SurrogateHand()
        hand.object_present = True
        net = make_network(seed)
        return run_cycles(net, hand, 80), net.weights_hidden_motor

    (a, wa), (b, wb), (c, _) = run(3), run(3), run(4)
    assert all(np.array_equal(x[0], y[0]) and x[1:] == y[1:] for x, y in zip(a, b))
    np.testing.assert_array_equal(wa, wb)
    assert any(not np.array_equal(x[0], y[0]) for x, y in zip(a, c))


def test_state_round_trip_continues_identically():
    net = make_network(9)
    hand = SurrogateHand()
    hand.object_present = True
    run_cycles(net, hand, 50)
    saved = json.loads(json.dumps(net.state()))
    servo = hand.servo.copy()
    tail_a = run_cycles(net, hand, 60)
    restored = LigandReceptorNetwork(net.spec, np.random.Generator(np.random.PCG64(12345)))
    restored.load_state(saved)
    hand_b = SurrogateHand()
    hand_b.object_present = True
    hand_b.servo = servo
    tail_b = run_cycles(restored, hand_b, 60)
    assert all(np.array_equal(x[0], y[0]) and x[1:] == y[1:] for x, y in zip(tail_a, tail_b))
    np.testing.assert_array_equal(net.weights_hidden_motor, restored.weights_hidden_motor)
    assert restored.cycle == net.cycle == 110


def test_load_state_rejects_other_specs_and_bad_weights():
    net = make_network(0)
    state = net.state()
    other = LigandReceptorNetwork(replace(net.spec, theta1=0.8), make_rngs(0)["controller"])
    with pytest.raises(ValueError, match="different NetworkSpec"):
        other.load_state(state)
    bad = json.loads(json.dumps(state))
    bad["weights_hidden_motor"][0][63] = 0.5  # hidden unit 63 (back row) feeds no motor neuron
    with pytest.raises(ValueError, match="no connection"):
        net.load_state(bad)
    bad = json.loads(json.dumps(state))
    bad["weights_hidden_motor"][0][0] = 1.5
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        net.load_state(bad)


# --- genome and spec -----------------------------------------------------------------------
def test_spec_vector_round_trip():
    spec = default_spec(1)
    x = spec_to_vector(spec)
    lo, hi = gene_bounds(spec)
    assert x.shape == lo.shape == hi.shape == (len(gene_names(spec)),)
    assert np.all((lo <= x) & (x <= hi))
    assert spec_from_vector(x, spec) == spec
    small = spec_from_vector(np.concatenate([[6, 7, 5, 8], x[4:]]), spec)
    assert small.hidden_shape == (6, 7) and small.motor_shape == (5, 8)
    assert small.hidden_receptors == spec.hidden_receptors[:42]
    assert spec_from_vector(spec_to_vector(small), spec) == small
    assert spec_from_vector(x + 0.4 * (np.arange(x.size) < 4), spec).hidden_shape == (8, 8)


def test_any_genome_vector_decodes_to_a_working_spec():
    template = default_spec()
    lo, hi = gene_bounds(template)
    rng = np.random.Generator(np.random.PCG64(21))
    vectors = [rng.uniform(lo, hi) for _ in range(25)]
    vectors += [rng.uniform(lo - 5 * (hi - lo), hi + 5 * (hi - lo)) for _ in range(5)]
    wild = rng.uniform(lo, hi)
    wild[::7] = np.nan
    vectors.append(wild)
    for x in vectors:
        spec = spec_from_vector(x, template)
        assert isinstance(spec, NetworkSpec)
        assert np.all((lo <= spec_to_vector(spec)) & (spec_to_vector(spec) <= hi))
        net = LigandReceptorNetwork(spec, np.random.Generator(np.random.PCG64(0)))
        for _ in range(3):
            out = net.step(rng.random(16))
            assert out.shape == (10,) and set(np.unique(out)) <= {0.0, 1.0}
            assert net.fired_random + net.fired_self <= net.n_motor == spec.n_motor


def test_spec_dict_json_round_trip_and_errors():
    spec = default_spec(2)
    d = json.loads(json.dumps(spec_to_dict(spec)))
    assert spec_from_dict(d) == spec
    with pytest.raises(ValueError, match="unknown keys"):
        spec_from_dict({**d, "colour": 1})
    missing = dict(d)
    del missing["theta1"]
    with pytest.raises(ValueError, match="theta1"):
        spec_from_dict(missing)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"theta1": 1.5}, "theta1"),
        ({"theta2": -0.1}, "theta2"),
        ({"affinity_alpha": 0.0}, "affinity_alpha"),
        ({"hidden_shape": (0, 8)}, "hidden_shape"),
        ({"learning_rate": -1.0}, "learning_rate"),
        ({"pressure_memory": 1.0}, "pressure_memory"),
        ({"finger_ligands": (1.0, 2.0)}, "finger_ligands"),
        ({"motor_shape": (4, 4)}, "motor_receptors: expected 16 units"),
        ({"sensor_receptors": [[1.0]] * 15 + [[1.0, 2.0]]}, "slot"),
        ({"sigmoid_slope": float("nan")}, "sigmoid_slope"),
    ],
)
def test_spec_validation_names_the_problem(change, message):
    with pytest.raises(ValueError, match=message):
        replace(default_spec(), **change)


def test_step_and_helpers_validate_inputs():
    net = make_network(0)
    with pytest.raises(ValueError, match="shape"):
        net.step(np.zeros(15))
    with pytest.raises(ValueError, match="non-finite"):
        net.step(np.full(16, np.nan))
    with pytest.raises(ValueError, match="finger_pressure_change"):
        net.step(np.zeros(16), True, np.zeros(4))
    field = np.arange(16) / 16
    np.testing.assert_allclose(finger_pressure(field), field[1:6] + np.array([0, *field[6:10]]))
    np.testing.assert_array_equal(
        finger_commands(np.array([1, 0, 0, 1, 1, 1, 0, 0, 1, 0])), [1, -1, 0, 0, 1]
    )
    assert len(SENSOR_NAMES) == 16 and SENSOR_NAMES[0] == "palm"
