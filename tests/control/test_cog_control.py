"""Cog's low level (seed 002 section 4.1): the PID loop of eq. 4.3 on the real motor and
tendon physics, and both reflexes -- in PyBullet, plus the numpy pieces on their own."""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.control.cog_control import PID, PIDGains, ReflexConfig, Reflexes
from devrobot.sim.cog_scene import CogScene
from devrobot.sim.hands import cog


@pytest.mark.parametrize("motor", [0, 2])  # the thumb, and the middle finger's coupled cable
def test_pid_step_response_settles_with_bounded_overshoot(motor):
    """A step of the target from 40 to 120 counts: the potentiometer gets there within 1 s
    (+-3 counts), overshoots by at most 15 % of the step, and ends on the target."""
    with CogScene() as s:
        t = np.zeros(4)
        t[motor] = 40
        s.set_targets(t)
        s.run(1.0)
        t[motor] = 120
        s.set_targets(t)
        pots = []
        s.run(2.0, lambda sc: pots.append(sc.pot_counts()[motor]))
    pots = np.array(pots)
    late = np.flatnonzero(np.abs(pots - 120) > 3)
    settle_s = 0.0 if len(late) == 0 else (late[-1] + 1) * s.control_dt
    assert settle_s < 1.0
    assert pots.max() - 120 <= 0.15 * 80
    assert abs(int(pots[-1]) - 120) <= 1


def test_pid_is_eq_4_3_with_anti_windup():
    """u = G (e + int e / T_I - T_D dp/dt), clipped; a saturated output stops integrating."""
    g = PIDGains(gain=0.01, integral_time=0.5, derivative_time=0.1, integral_limit=0.5)
    pid = PID(1, g)
    u = pid.step([10.0], np.array([0.0]), 0.01)  # first call: no derivative yet
    assert u[0] == pytest.approx(0.01 * (10 + 10 * 0.01 / 0.5))
    u = pid.step([10.0], np.array([2.0]), 0.01)  # moved 2 counts in 0.01 s: -T_D * 200
    integral = 10 * 0.01 + 8 * 0.01
    assert u[0] == pytest.approx(0.01 * (8 + integral / 0.5 - 0.1 * 200))
    pid = PID(1, g, duty_limit=np.array([0.2]))
    for _ in range(100):
        u = pid.step([200.0], np.array([0.0]), 0.01)
    assert u[0] == pytest.approx(0.2)
    assert pid.integral[0] == pytest.approx(0.0)  # saturated from the start: never wound up


def test_reflexes_overwrite_the_commands():
    r = Reflexes(ReflexConfig())
    targets = np.array([0.0, 0.0, 50.0, 0.0])
    pot = np.array([0.0, 10.0, 50.0, 20.0])
    out, curled, released = r.apply(targets, pot, np.array([0, 0, 0, 0]), 0.0, 0.01)
    assert not curled.any() and np.array_equal(out, targets)  # palm untouched: nothing
    out, curled, released = r.apply(targets, pot, np.array([0, 40, 0, 0]), 20.0, 0.01)
    assert curled.tolist() == [True, False, True, True]  # index already reads 40 >= 30
    assert out[1] == 0.0 and out[0] > 0.0 and out[3] > pot[3]
    out, curled, released = r.apply(targets, pot, np.array([0, 0, 250, 0]), 0.0, 0.01)
    assert released.tolist() == [False, False, True, False]
    assert out[2] == pytest.approx(pot[2] - ReflexConfig().release_step)


def test_curling_reflex_curls_every_finger_until_its_reading_reaches_30():
    """An object just touching the palm (weak stimulus) -> every motor curls; each stops where
    its finger's FSR reads 30 or more, and holds there."""
    with CogScene(reflexes=Reflexes()) as s:
        s.place_object("cog-4", (0.06, 0.0, cog.PALM_HALF_THICKNESS + 0.025 - 0.0005))
        history = []
        s.run(4.0, lambda sc: history.append(sc.targets.copy()))
        fsr = s.fsr_now()
        finger = np.array([fsr[idx].max() for idx in s._finger_fsr])
        pot = s.pot_counts()
    history = np.array(history)
    assert s.reflexes.curling
    assert (finger >= ReflexConfig().curl_stop).all()
    assert (pot > 40).all()  # every motor moved in
    np.testing.assert_allclose(history[-1], history[-50], atol=1.0)  # stopped: holding


def test_releasing_reflex_moves_the_finger_away_from_an_intolerable_force():
    """The middle finger rests on a hard object; the experimenter pushes the object into it:
    the finger's FSR passes the release level and the finger backs away (its pot falls). The
    FSR film reads a hard object's line contact lower than a spread load (`cog_scene`'s film
    model): the level here is what the pushed hard object reaches (about 4 N of contact
    force), below the default 140 (about 4 N over a whole FSR; a line contact stays below)."""
    assert ReflexConfig().release_level == 140
    with CogScene(reflexes=Reflexes()) as s:
        s.reflexes.config = ReflexConfig(curl_high=0, release_level=100)  # no curling here
        xyz = np.array([0.055, 0.0, 0.035])  # on the palmar side of the raised proximal
        s.place_object("cog-8", tuple(xyz))
        s.set_targets([0, 0, 120, 0])
        s.run(1.5)
        before = int(s.pot_counts()[2])
        c = s.backend.client
        released_seen = []
        for _ in range(30):  # push 2 mm per 0.05 s into the finger (+x)
            xyz = xyz + np.array([0.002, 0.0, 0.0])
            c.changeConstraint(s.support, jointChildPivot=s.palm_to_world(xyz).tolist(),
                               maxForce=200.0)  # fmt: skip
            s.run(0.05)
            released_seen.append(bool(s.last_reflex[1][2]))
        after = int(s.pot_counts()[2])
    assert any(released_seen)
    assert after < before - 10


def test_compiled_pid_gives_the_numpy_reference_numbers():
    from devrobot.control import cog_control

    rng = np.random.default_rng(0)
    a = [np.zeros(4), np.full(4, np.nan), np.empty(4)]
    b = [np.zeros(4), np.full(4, np.nan), np.empty(4)]
    limit = np.array([1.0, 0.5, 0.3, 1.0])
    for _ in range(200):
        target, measured = rng.uniform(0, 255, 4), rng.uniform(0, 255, 4)
        cog_control._pid_step(0.02, 0.3, 0.02, 7.5, limit, *a[:2], target, measured, 0.01, a[2])
        cog_control._pid_numpy(0.02, 0.3, 0.02, 7.5, limit, *b[:2], target, measured, 0.01, b[2])
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
