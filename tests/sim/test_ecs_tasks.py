"""The handover and ball-hit props of seed 003 in a bare PyBullet world (no hand: the held
object is fixed by a constraint standing in for the grasp)."""

import numpy as np
import pytest

from devrobot.config import GRASP_PHYSICS
from devrobot.sim import ecs_tasks as T
from devrobot.sim._bullet import pybullet
from devrobot.sim.backend import Backend
from devrobot.sim.objects import spawn


@pytest.fixture
def backend():
    b = Backend(GRASP_PHYSICS)
    yield b
    b.close()


def test_racket_mass_properties():
    g = T.RACKET
    assert g.bar_radius == pytest.approx(0.043)
    com, inertia = g.mass_properties()
    assert g.mass == pytest.approx(0.069)
    assert com[:2] == pytest.approx([0, 0]) and 0 < com[2] < g.head_centre_z
    # about the handle's axis: every part is centred on it (no parallel-axis terms)
    x, y, _ = g.head_size
    axial = g.head_mass * (x * x + y * y) / 12 + g.bar_mass * g.bar_radius**2
    axial += g.shaft_mass * g.shaft_radius**2 / 2
    assert inertia[2] == pytest.approx(axial)
    assert (inertia > 0).all()


@pytest.mark.parametrize("side, sign", [("left", -1), ("right", 1)])
def test_shuttle_hit_twists_the_racket_by_its_side(backend, side, sign):
    c = backend.client
    rk = T.spawn_racket(c, [0.0, 0.0, 0.3], np.eye(3))
    origin, rot = T.racket_frame(c, rk)
    assert origin == pytest.approx([0.0, 0.0, 0.3])
    com = c.getBasePositionAndOrientation(rk)[0]
    c.createConstraint(rk, -1, -1, -1, pybullet.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0], com)
    shuttle = T.Shuttlecock(c, origin + rot @ T.hit_point(side, 0.5, 0.0), rot[:, 1], rk)
    spin = []
    t = 0.0
    for _ in range(240):
        shuttle.update(t)
        backend.step(1)
        t += backend.physics_dt
        if shuttle.impact_t is not None:
            spin.append(c.getBaseVelocity(rk)[1][2])
    # a quarter swing of a 0.52 m pendulum from 45 deg: ~0.4 s, ~1.6 m/s at the face
    assert shuttle.impact_t == pytest.approx(0.41, abs=0.04)
    assert 1.3 < shuttle.impact_speed < 1.8
    peak = spin[int(np.argmax(np.abs(spin)))]
    assert np.sign(peak) == sign  # left: clockwise seen from the top (twist_cw)
    shuttle.remove()
    assert shuttle.removed


def test_hit_schedule_is_balanced_shuffled_and_spaced():
    rng = np.random.default_rng(3)
    plans = [T.hit_schedule(rng, 10) for _ in range(4)]
    for plan in plans:
        sides = [h.side for h in plan]
        assert sides.count("left") == 5 and sides.count("right") == 5
        gaps = np.diff([h.release_s for h in plan])
        assert (gaps >= 2.5).all() and (gaps <= 2.8 + 1e-9).all()
    assert len({tuple(h.side for h in plan) for plan in plans}) > 1
    assert len(T.hit_schedule(rng, 3)) == 3
    with pytest.raises(ValueError, match="side"):
        T.hit_point("middle", 0.5, 0.0)


def test_holder_takes_the_egg_once_the_hand_lets_go(backend):
    c = backend.client
    egg = spawn(backend, T.EGG, np.array([0.0, 0.0, 0.3]))
    hand = c.createConstraint(egg, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                              [0.0, 0.0, 0.3])  # fmt: skip
    monitor = T.EggMonitor(c, egg, hand_body=-1)
    plan = T.draw_holder_plan(np.random.default_rng(1), [0.0, 0.0, 1.0], delay_s=(0.2, 0.3))
    assert np.dot(plan.pull, [0, 0, 1]) > np.cos(np.radians(T.PULL_CONE_DEG)) - 1e-9
    holder = T.Holder(c, egg, plan)
    t, released_at = 0.0, None
    for _ in range(int(3.0 / backend.physics_dt)):
        holder.update(t)
        backend.step(1)
        t += backend.physics_dt
        monitor.sample()
        if holder.pull_started is not None and released_at is None:
            if t - holder.pull_started > 0.05:  # the hand opens
                c.removeConstraint(hand)
                released_at = t
    assert holder.attached and holder.stage == "hold"
    assert released_at is not None
    assert holder.holds_egg()
    assert not monitor.dropped
    egg_z = c.getBasePositionAndOrientation(egg)[0][2]
    assert egg_z > 0.3 + 0.05  # taken up and away


def test_holder_that_misses_gives_up(backend):
    c = backend.client
    egg = spawn(backend, T.EGG, np.array([0.0, 0.0, 0.3]))
    c.createConstraint(egg, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, 0.3])
    plan = T.draw_holder_plan(np.random.default_rng(2), [0.0, 0.0, 1.0], delay_s=(0.0, 0.01))
    holder = T.Holder(c, egg, plan)
    c.removeBody(egg)  # the egg is gone before the person reaches it
    holder.egg = spawn(backend, T.EGG, np.array([0.5, 0.0, 0.3]))
    t = 0.0
    for _ in range(int(2.5 / backend.physics_dt)):
        holder.update(t)
        backend.step(1)
        t += backend.physics_dt
    assert holder.stage == "hold" and not holder.attached
