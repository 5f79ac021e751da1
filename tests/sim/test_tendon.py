"""The virtual tendon model on its own (no pybullet): the compiled kernel against the numpy
reference, the sign of tensions, the adaptive joint mechanism (seed 004 eqs. 1-3), servo
stall, the stability check and the hand description's validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from devrobot.sim.hands import tendon as tendon_mod
from devrobot.sim.hands.builder import hand_model
from devrobot.sim.hands.model import JointSpring, Servo, Tendon, TendonRoute
from devrobot.sim.hands.tendon import (
    GUIDE_STOP,
    TendonDrive,
    UnstableHandError,
    adaptive_arm,
    check_stability,
    tendon_arrays,
    tendon_step_numpy,
)

DT = 1.0 / 300.0  # the shipped hand's physics step (s)


@pytest.fixture(scope="module")
def model():
    return hand_model("tendon13")


@pytest.fixture(scope="module")
def arrays(model):
    return tendon_arrays(model)


def random_state(a, rng: np.random.Generator) -> tuple:
    """A physically possible state: joint angles within a little of their range (rad), speeds
    up to +-10 rad/s, spools anywhere in the servos' ranges, tensions 0..stall (N) and guide
    angles theta1 in [0, 1.2] rad where there is a guide (0 elsewhere, as the drive keeps)."""
    n_t, n_j = a.arm.shape
    q = rng.uniform(-0.1, 1.7, n_j)
    dq = rng.uniform(-10.0, 10.0, n_j)
    spool = rng.uniform(np.radians(-100.0), np.radians(240.0), n_t)
    tension = rng.uniform(0.0, 1.0, n_t) * a.stall_tension
    tension[rng.random(n_t) < 0.3] = 0.0  # some slack tendons
    theta1 = np.where(a.guide, rng.uniform(0.0, 1.2, (n_t, n_j)), 0.0)
    return q, dq, spool, tension, theta1


def kernel_step(a, q, dq, spool, tension, theta1):
    """The numba kernel on copies (it works in place); same outputs as `tendon_step_numpy`."""
    spool, tension, theta1 = spool.copy(), tension.copy(), theta1.copy()
    torque = np.zeros(len(q))
    tendon_mod._tendon_step_kernel(
        a.arm, a.guide, a.lever, a.rest_offset, a.guide_spring, a.phi, a.stiffness, a.spool,
        a.stall_tension, a.spring, a.rest, a.damping, q, dq, spool, tension, theta1, torque,
    )  # fmt: skip
    return torque, tension, theta1, spool


def converged_arm(a, force: float, start=None, passes: int = 60) -> tuple:
    """The fixed point of eqs. 2-3 for every route at tension `force` (N), reached by warm-
    started passes as the drive does from step to step; (arm (t, j) m, theta1 (t, j) rad)."""
    theta1 = np.zeros_like(a.arm) if start is None else start
    tension = np.full(a.n_tendons, float(force))
    for _ in range(passes):
        arm, theta1 = adaptive_arm(tension, theta1, a)
    return arm, theta1


# -- kernel == reference ---------------------------------------------------------------------------
@pytest.mark.skipif(not tendon_mod.HAVE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("seed", range(40))
def test_kernel_equals_numpy_reference(arrays, seed):
    rng = np.random.default_rng(seed)
    state = random_state(arrays, rng)
    ref = tendon_step_numpy(arrays, *state)
    got = kernel_step(arrays, *state)
    for what, r, g in zip(("torque", "tension", "theta1", "spool"), ref, got):
        np.testing.assert_allclose(g, r, rtol=1e-12, atol=1e-14, err_msg=what)


@pytest.mark.skipif(not tendon_mod.HAVE_NUMBA, reason="numba not installed")
def test_drive_with_kernel_equals_drive_with_numpy(model, monkeypatch):
    """A whole drive over 200 steps of a moving hand, kernel on and off: the same torques."""

    def run() -> np.ndarray:
        drive = TendonDrive(model, DT)
        drive.set_targets(np.radians(np.linspace(-50.0, 200.0, len(drive.servo_angle))))
        rng = np.random.default_rng(7)
        out = []
        for k in range(200):
            q = 0.8 + 0.8 * np.sin(0.02 * k + np.arange(len(drive.arrays.joints)))
            out.append(drive.step(q, rng.normal(0.0, 1.0, len(q))).copy())
        return np.array(out)

    with_kernel = run()
    monkeypatch.setattr(tendon_mod, "HAVE_NUMBA", False)
    np.testing.assert_allclose(run(), with_kernel, rtol=1e-10, atol=1e-13)


# -- tension is never negative ---------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(20))
def test_tension_never_negative_and_never_above_stall(arrays, seed):
    state = random_state(arrays, np.random.default_rng(100 + seed))
    _, tension, _, _ = tendon_step_numpy(arrays, *state)
    assert (tension >= 0.0).all()
    assert (tension <= arrays.stall_tension).all()


def test_slack_flexor_pushes_nothing(model, arrays):
    """Flexor servo at 0, finger flexed: the flexor's path is longer than its cable, it is slack
    (zero tension) and the joint torques are those of the other tendons and the springs."""
    t = [x.name for x in model.tendons].index("index_flexor")
    cols = [arrays.joints.index(j) for j in ("index_mcp", "index_pip", "index_dip")]
    q = np.zeros(len(arrays.joints))
    q[cols] = np.radians([40.0, 50.0, 30.0])
    dq = np.zeros_like(q)
    spool = np.zeros(arrays.n_tendons)
    torque, tension, _, _ = tendon_step_numpy(
        arrays, q, dq, spool, np.zeros(arrays.n_tendons), np.zeros_like(arrays.arm)
    )
    assert tension[t] == 0.0
    ext = [x.name for x in model.tendons].index("index_extensor")
    assert tension[ext] > 0.0  # the extensor's path shortened: it is taut and pulls open
    without = dataclasses.replace(arrays, arm=arrays.arm.copy(), guide=arrays.guide.copy())
    without.arm[t] = 0.0
    without.guide[t] = False
    torque_without, _, _, _ = tendon_step_numpy(
        without, q, dq, spool, np.zeros(arrays.n_tendons), np.zeros_like(arrays.arm)
    )
    np.testing.assert_array_equal(torque, torque_without)
    assert (torque[cols] < 0.0).all()  # springs and extensor open the finger


# -- adaptive joint mechanism (eqs. 1-3) -----------------------------------------------------------
def test_adaptive_arm_at_zero_tension_is_the_rest_geometry(arrays):
    arm, theta1 = converged_arm(arrays, 0.0)
    x0, lever, phi = arrays.rest_offset, arrays.lever, arrays.phi
    rest_theta1 = np.arctan(x0 * np.sin(phi) / (lever - x0 * np.cos(phi)))  # eq. 2 at x = x0
    g = arrays.guide
    assert g.sum() == 5 * 3 - 1  # every flexion joint of the flexors (the thumb has two)
    np.testing.assert_allclose(theta1[g], rest_theta1[g], rtol=1e-12)
    np.testing.assert_allclose(np.abs(arm[g]), lever[g] * np.sin(rest_theta1[g]), rtol=1e-12)
    np.testing.assert_array_equal(arm[~g], arrays.arm[~g])  # constant arms stay constant
    # one pass from a cold start already gives the rest geometry (no load: x = x0 at once)
    one, _ = adaptive_arm(np.zeros(arrays.n_tendons), np.zeros_like(arrays.arm), arrays)
    np.testing.assert_allclose(one, arm, rtol=1e-12)


def test_adaptive_arm_grows_with_tension_and_stays_below_the_lever(arrays):
    """Converged arms for tensions 0..stall: strictly growing, a fixed point of eqs. 2-3, below
    the guide's stop arm (x <= 0.9 L) and the lever L."""
    g = arrays.guide
    forces = np.linspace(0.0, arrays.stall_tension.max(), 41)
    arms, theta1 = [], None
    for force in forces:
        arm, theta1 = converged_arm(arrays, force, start=theta1)
        arms.append(np.abs(arm[g]))
        # fixed point: x from eq. 3 gives back theta1 through eq. 2
        x = arrays.rest_offset + force * np.cos(theta1 + arrays.phi) / arrays.guide_spring
        x = np.clip(x, arrays.rest_offset, GUIDE_STOP * arrays.lever)
        again = np.arctan2(x * np.sin(arrays.phi), arrays.lever - x * np.cos(arrays.phi))
        np.testing.assert_allclose(again[g], theta1[g], rtol=1e-9, err_msg=f"F = {force} N")
    arms = np.array(arms)
    assert (np.diff(arms, axis=0) > 0.0).all(), "the arm must grow with the tension"
    lever = arrays.lever[g]
    assert (arms < np.abs(arrays.max_arm()[g]) + 1e-15).all()
    assert (arms < lever).all()
    # at the stall tension the mechanism has really moved: the arm is clearly longer than at rest
    assert (arms[-1] > 1.3 * arms[0]).all()


def test_torque_is_arm_times_tension_minus_spring_and_damping(model, arrays):
    """tau_j = sum_t r_tj F_t - k_j (q_j - q0_j) - b_j dq_j with the step's own arms."""
    rng = np.random.default_rng(5)
    q, dq, spool, tension, theta1 = random_state(arrays, rng)
    torque, new_tension, new_theta1, _ = tendon_step_numpy(arrays, q, dq, spool, tension, theta1)
    arm = np.where(
        arrays.guide, np.sign(arrays.arm) * arrays.lever * np.sin(new_theta1), arrays.arm
    )  # eq. 1
    expect = arm.T @ new_tension - arrays.spring * (q - arrays.rest) - arrays.damping * dq
    np.testing.assert_allclose(torque, expect, rtol=1e-12, atol=1e-15)


# -- stall -----------------------------------------------------------------------------------------
def test_stalled_servo_is_back_driven_and_tension_capped(model):
    """A servo winding a tendon over a blocked finger: the tension stops at stall_torque /
    spool_radius and the servo angle is pushed back so that the stretch holds exactly that."""
    drive = TendonDrive(model, DT)
    a = drive.arrays
    names = [t.name for t in model.tendons]
    t = names.index("middle_flexor")
    servo = a.servo_of[t]
    spec = {s.name: s for s in model.servos}["middle_flexor"]
    stall = spec.stall_torque / spec.spool_radius
    assert a.stall_tension[t] == pytest.approx(stall)
    target = np.zeros(len(drive.servo_angle))
    target[servo] = np.radians(240.0)
    drive.set_targets(target)
    q = np.zeros(len(a.joints))  # the finger is held straight (blocked)
    dq = np.zeros_like(q)
    seen = []
    for _ in range(300):  # 1 s: the servo alone would reach 240 deg in 0.8 s
        drive.step(q, dq)
        seen.append((drive.tension[t], drive.servo_angle[servo]))
    tension, angle = np.array(seen).T
    assert tension.max() <= stall + 1e-12
    assert tension[-1] == pytest.approx(stall)
    assert angle[-1] < np.radians(240.0) - 0.5  # far short of its target: back-driven
    # where it stopped, the stretch of the tendon is the one that carries the stall tension
    assert angle[-1] * a.spool[t] == pytest.approx(stall / a.stiffness[t], rel=1e-9)
    assert np.diff(angle).min() >= -1e-12  # back-driving never sends it backwards on a still q


def test_servo_moves_at_limited_speed(model):
    drive = TendonDrive(model, DT)
    start = drive.servo_angle.copy()
    drive.set_targets(start + 1.0)
    drive.step(np.zeros(len(drive.arrays.joints)), np.zeros(len(drive.arrays.joints)))
    step = drive.servo_angle - start
    np.testing.assert_allclose(step, np.minimum(drive.servo_speed * DT, 1.0), rtol=1e-12)


# -- stability check -------------------------------------------------------------------------------
def test_shipped_hand_is_stable_at_its_physics_step(model, arrays):
    check_stability(model, arrays, DT)


def test_too_large_physics_step_is_refused_naming_a_joint(model, arrays):
    with pytest.raises(UnstableHandError, match=r"physics step 0\.05 s.*mostly joint '\w+'"):
        check_stability(model, arrays, 0.05)
    with pytest.raises(UnstableHandError, match="joint"):
        TendonDrive(model, 0.05)


def test_too_stiff_tendon_is_refused_naming_a_joint(model, arrays):
    stiff = dataclasses.replace(arrays, stiffness=arrays.stiffness * 1e4)
    with pytest.raises(UnstableHandError, match=r"stiffness unstable.*mostly joint '\w+'"):
        check_stability(model, stiff, DT)


def test_too_much_damping_is_refused(model, arrays):
    damped = dataclasses.replace(arrays, damping=arrays.damping * 10.0)
    with pytest.raises(UnstableHandError, match=r"damping unstable.*b dt / I"):
        check_stability(model, damped, DT)


# -- the description's own checks -----------------------------------------------------------------
def test_validate_tendon_naming_an_unknown_joint(model):
    bad = Tendon("ghost", "index_flexor", (TendonRoute("index_wrist", 0.01),))
    with pytest.raises(ValueError, match="tendon 'ghost' names unknown joint 'index_wrist'"):
        dataclasses.replace(model, tendons=[*model.tendons, bad])


def test_validate_tendon_naming_an_unknown_servo(model):
    bad = Tendon("ghost", "no_servo", (TendonRoute("index_mcp", 0.01),))
    with pytest.raises(ValueError, match="tendon 'ghost' names unknown servo 'no_servo'"):
        dataclasses.replace(model, tendons=[*model.tendons, bad])


def test_validate_tendon_joint_without_spring(model):
    springs = [s for s in model.springs if s.joint != "ring_pip"]
    with pytest.raises(ValueError, match=r"without a spring/damper: \['ring_pip'\]"):
        dataclasses.replace(model, springs=springs)


@pytest.mark.parametrize("group", ["servo", "tendon", "pad"])
def test_validate_duplicate_names(model, group):
    attr = {"servo": "servos", "tendon": "tendons", "pad": "pads"}[group]
    items = getattr(model, attr)
    with pytest.raises(ValueError, match=rf"duplicate {group} names \['{items[0].name}'\]"):
        dataclasses.replace(model, **{attr: [*items, items[0]]})


def test_validate_spring_on_unknown_joint(model):
    with pytest.raises(ValueError, match="spring names unknown joint 'elbow'"):
        dataclasses.replace(model, springs=[*model.springs, JointSpring("elbow", 0.1, 0.0)])


def test_position_servo_needs_a_joint():
    with pytest.raises(ValueError, match="position servo 'p' names no joint"):
        Servo("p", kind="position")


# -- end stops -------------------------------------------------------------------------------------
def test_end_stop_takes_only_the_load_that_would_push_through_it(model):
    """`stop_torque`: untouched away from the stops; never reverses or grows a torque; a joint
    driven at a stop lands exactly on it after one semi-implicit Euler step; a joint beyond its
    stop is not pushed further."""
    drive = TendonDrive(model, DT)
    lo, hi, inertia = drive.stop_lower, drive.stop_upper, drive.stop_inertia
    assert np.isfinite(lo).all() and (inertia > 0).all()
    rng = np.random.default_rng(3)
    counts = np.zeros(2, dtype=int)
    for _ in range(200):
        q = rng.uniform(lo - 0.05, hi + 0.05)
        dq = rng.normal(0.0, 3.0, len(q))
        torque = rng.normal(0.0, 0.05, len(q))
        cut = tendon_mod.stop_torque(torque, q, dq, lo, hi, inertia, DT)
        assert (np.sign(cut) * np.sign(torque) >= 0).all() and (np.abs(cut) <= np.abs(torque)).all()
        landing = q + dq * DT + cut / inertia * DT**2
        free = q + dq * DT
        changed = cut != torque
        # where it cut, the joint lands on the stop, or (already past it) gets no push outwards
        on_stop = np.isclose(landing, np.where(torque < 0, lo, hi), atol=1e-12)
        assert (on_stop | (cut == 0.0))[changed].all()
        past = changed & (cut == 0.0)
        assert ((free <= lo) | (free >= hi))[past].all()
        full = q + dq * DT + torque / inertia * DT**2
        inside = (full >= lo) & (full <= hi)  # the whole torque keeps it within its range
        np.testing.assert_array_equal(cut[inside], torque[inside])
        counts += (changed.sum(), inside.sum())
    assert counts.min() > 100  # both cases were met many times


@pytest.mark.skipif(not tendon_mod.HAVE_NUMBA, reason="numba not installed")
def test_fused_drive_step_gives_the_same_bits_as_its_parts(model):
    """`TendonDrive.step` runs as one compiled call; the same step made of its parts (numpy
    servo motion, `_tendon_step_kernel`, back-drive, `stop_torque`: the code it replaced)
    gives bit-identical torques, tensions, guide angles and servo angles over 400 steps."""
    fused, parts = TendonDrive(model, DT), TendonDrive(model, DT)
    a = parts.arrays
    rng = np.random.default_rng(11)
    for k in range(400):
        if k % 40 == 0:
            target = rng.uniform(np.radians(-100.0), np.radians(240.0), len(parts.servo_angle))
            fused.set_targets(target)
            parts.set_targets(target)
        q = rng.uniform(parts.stop_lower - 0.02, parts.stop_upper + 0.02)
        dq = rng.normal(0.0, 2.0, len(q))
        torque = fused.step(q, dq)
        # the parts
        limit = parts.servo_speed * DT
        parts.servo_angle += np.clip(parts.servo_target - parts.servo_angle, -limit, limit)
        spool = parts.servo_angle[a.servo_of]
        tendon_mod._tendon_step_kernel(
            a.arm, a.guide, a.lever, a.rest_offset, a.guide_spring, a.phi, a.stiffness,
            a.spool, a.stall_tension, a.spring, a.rest, a.damping, q, dq, spool,
            parts.tension, parts.theta1, parts.torque,
        )  # fmt: skip
        back = np.full(len(parts.servo_angle), np.inf)
        np.minimum.at(back, a.servo_of, spool)
        parts.servo_angle = np.minimum(parts.servo_angle, back)
        expect = tendon_mod.stop_torque(
            parts.torque, q, dq, parts.stop_lower, parts.stop_upper, parts.stop_inertia, DT
        )
        assert torque.tobytes() == expect.tobytes(), k
        assert fused.tension.tobytes() == parts.tension.tobytes(), k
        assert fused.theta1.tobytes() == parts.theta1.tobytes(), k
        assert fused.servo_angle.tobytes() == parts.servo_angle.tobytes(), k
