"""Kinematic sampling: swept random-step moves that stop at first contact.

Scene as in a kinematic session: `PhysicsConfig(contact_breaking_threshold=0.08)` and a query
threshold of 0.08 m. Ground truth for "would it interpenetrate" comes from sampling the
joint-space segment densely with teleport + collision query, independently of the sweep. The
certified sweep (`KinematicSampler.sweep`, collision proxies) and the stepped one it replaced
(`sweep_stepped`, the reference) follow the same stopping rule.
"""

from __future__ import annotations

import numpy as np
import pytest

from devrobot.config import KinematicConfig, PhysicsConfig, RandomStepConfig, TorsoConfig
from devrobot.control.kinematic import KinematicSampler
from devrobot.sim.scene import SelfTouchScene

pytestmark = pytest.mark.physics

THRESHOLD = 0.08
CONFIG = KinematicConfig()
LEFT, RIGHT = 3, 19


def make_scene(hand_joints: str = "none") -> SelfTouchScene:
    return SelfTouchScene(
        physics=PhysicsConfig(contact_breaking_threshold=THRESHOLD),
        torso=TorsoConfig(hand_joints=hand_joints),
    )


@pytest.fixture(scope="module")
def scene():
    s = make_scene()
    yield s
    s.close()


@pytest.fixture(scope="module", params=["none", "spread"])
def any_scene(request):
    """The rigid hand and the hand with its finger spread articulated (the experiment's)."""
    s = make_scene(request.param)
    yield s
    s.close()


def sampler(scene, seed: int = 0) -> KinematicSampler:
    return KinematicSampler(scene, CONFIG, RandomStepConfig(), np.random.default_rng(seed))


def pose(scene, left=(), right=()) -> np.ndarray:
    q = scene.torso.rest_motors_deg.copy()
    q[LEFT : LEFT + len(left)] = left
    q[RIGHT : RIGHT + len(right)] = right
    return q


def depth_at(scene, q) -> float:
    scene.set_configuration(q)
    return scene.max_penetration()


def penetrating_pairs(scene) -> set[tuple[int, int]]:
    ids, distance = scene.contact_distances()
    return {(int(a), int(b)) for a, b in ids[distance < 0][:, 2:]}


def dense_depths(scene, q0, q1, s_max: float = 1.0, n: int = 1001) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, s_max, n)
    return s, np.array([depth_at(scene, q0 + x * (q1 - q0)) for x in s])


def check_stop(scene, q0, q1, result) -> None:
    """The sweep stopped at a new contact, within max_depth, and never went deeper before."""
    assert result.reason in ("contact", "depth")
    assert 0.0 < result.s < 1.0
    np.testing.assert_allclose(result.motors_deg, q0 + result.s * (q1 - q0), atol=1e-9)
    scene.set_configuration(q0)
    before = penetrating_pairs(scene)
    scene.set_configuration(result.motors_deg)
    assert 0.0 < scene.max_penetration() <= CONFIG.max_depth
    assert result.depth == pytest.approx(scene.max_penetration())
    assert penetrating_pairs(scene) - before, "no new pair in contact where it stopped"
    s, depth = dense_depths(scene, q0, q1, result.s)
    assert depth.max() <= CONFIG.max_depth + 1e-9, "went deeper than max_depth before stopping"


# -- the random walk -----------------------------------------------------------------------------
def test_walk_records_only_shallow_configurations_and_feels_its_stops(scene):
    ks = sampler(scene, seed=3)
    proposed = []
    walk_next = ks.walk.next_targets

    def spy(clip):
        proposed.append(walk_next(clip).copy())
        return proposed[-1]

    ks.walk.next_targets = spy
    ks.reset()
    stops = felt = 0
    for _ in range(300):
        q0 = ks.current.copy()
        redrawn = ks.redrawn
        result = ks.next_sample()
        q1 = proposed[-1]
        depth = scene.max_penetration()
        assert depth <= CONFIG.max_depth + 1e-12
        assert result.depth == pytest.approx(depth)
        # the scene is left at the recorded configuration
        np.testing.assert_allclose(scene.torso.motor_positions_deg(), result.motors_deg,
                                   atol=1e-9)  # fmt: skip
        np.testing.assert_array_equal(ks.current, result.motors_deg)
        if result.reason == "target":
            if ks.redrawn == redrawn:  # a redrawn restart pose replaces the proposal
                np.testing.assert_array_equal(result.motors_deg, q1)
            np.testing.assert_array_equal(result.motors_deg, ks.walk.targets)
            continue
        assert result.reason in ("contact", "depth")
        np.testing.assert_allclose(result.motors_deg, q0 + result.s * (q1 - q0), atol=1e-9)
        assert 0.0 <= result.s <= 1.0  # s = 1: the target itself is a (shallow) contact
        if result.reason == "contact":
            assert depth > 0.0
        stops += 1
        touched = scene.chips_touched()
        if any(v.any() for v in touched.values()):
            felt += 1
            assert scene.read_skin().touched_part_pairs
    assert stops >= 30, f"only {stops} of 300 moves stopped on contact"
    assert felt >= 0.5 * stops, f"only {felt} of {stops} contact stops read touch"


def test_same_seed_same_sequence(scene):
    def run(s, seed):
        ks = sampler(s, seed)
        ks.reset()
        out = []
        for _ in range(150):
            r = ks.next_sample()
            out.append((r.reason, r.s, r.depth, r.checks, r.motors_deg.copy()))
        return out

    other = make_scene()
    try:
        a, b, c = run(scene, 5), run(other, 5), run(scene, 6)
    finally:
        other.close()
    for x, y in zip(a, b, strict=True):
        assert x[:4] == y[:4]
        np.testing.assert_array_equal(x[4], y[4])
    assert any(x[0] != z[0] or not np.array_equal(x[4], z[4]) for x, z in zip(a, c))


# -- the stopping rule ---------------------------------------------------------------------------
def test_sweep_into_the_torso_stops_at_first_contact(scene):
    q0 = pose(scene, (0, 10, 0, 90))  # forearm forward
    q1 = pose(scene, (0, 10, 80, 90))  # forearm swung 6 cm deep into the chest
    assert depth_at(scene, q0) == 0.0
    assert depth_at(scene, q1) > 0.04
    result = sampler(scene).sweep(q0, q1)
    check_stop(scene, q0, q1, result)
    scene.set_configuration(result.motors_deg)
    assert ("left_forearm", "torso") in scene.read_skin().touched_part_pairs
    assert scene.chips_touched()["left_forearm"].any()


# The left hand, forearm swung inward, sweeps down past the right forearm held across the chest:
# start and end contact-free, 2.6 cm deep in the middle.
FOREARM_CROSSING = (((-90, 0, 75, 80), (-60, 30, 75, 60)), ((-25, 0, 75, 80), (-60, 30, 75, 60)))
# The same kind of move past the right hand: a thinner obstacle (1 cm deep, 9 % of the path).
HAND_CROSSING = (((-85, 20, 65, 60), (-50, 30, 75, 65)), ((-30, 20, 65, 60), (-50, 30, 75, 65)))


def crossing(scene, case) -> tuple[np.ndarray, np.ndarray]:
    (l0, r0), (l1, r1) = case
    return pose(scene, l0, r0), pose(scene, l1, r1)


@pytest.mark.parametrize("case", [FOREARM_CROSSING, HAND_CROSSING], ids=["forearm", "hand"])
def test_crossing_cases_are_thin_obstacles_between_free_ends(any_scene, case):
    scene = any_scene
    q0, q1 = crossing(scene, case)
    for q in (q0, q1):
        scene.set_configuration(q)
        _, distance = scene.contact_distances()
        assert not (distance < 0).any()
    s, depth = dense_depths(scene, q0, q1, n=401)
    assert depth.max() > 0.005
    assert (depth > 0).mean() < 0.4  # contact only over a stretch in the middle
    scene.set_configuration(q0 + s[depth.argmax()] * (q1 - q0))
    pairs = scene.read_skin().touched_part_pairs
    assert pairs and all(a.startswith("left_") and b.startswith("right_") for a, b in pairs)


@pytest.mark.parametrize("stepped", [False, True], ids=["certified", "stepped"])
def test_sweep_does_not_tunnel_through_the_other_forearm(any_scene, stepped):
    scene = any_scene
    q0, q1 = crossing(scene, FOREARM_CROSSING)
    ks = sampler(scene)
    result = ks.sweep_stepped(q0, q1) if stepped else ks.sweep(q0, q1)
    check_stop(scene, q0, q1, result)
    scene.set_configuration(result.motors_deg)
    assert ("left_hand", "right_forearm") in scene.read_skin().touched_part_pairs


@pytest.mark.parametrize("stepped", [False, True], ids=["certified", "stepped"])
def test_sweep_does_not_tunnel_through_the_other_hand(any_scene, stepped):
    scene = any_scene
    q0, q1 = crossing(scene, HAND_CROSSING)
    ks = sampler(scene)
    result = ks.sweep_stepped(q0, q1) if stepped else ks.sweep(q0, q1)
    check_stop(scene, q0, q1, result)


def taxels_world(scene) -> np.ndarray:
    skin, torso = scene.skin, scene.torso
    links = sorted(skin.link_taxels)
    pos, rot = torso.link_world_poses(links)
    out = np.zeros_like(skin.taxel_position)
    for k, link in enumerate(links):
        sl = skin.link_taxels[link]
        out[sl] = skin.taxel_position[sl] @ rot[k].T + pos[k]
    return out


def test_stepped_sweep_steps_at_most_sweep_step_when_nothing_is_near(scene):
    ks = sampler(scene)
    ks.proxies = None  # the stepped sweep checks with PyBullet every sweep_step
    checked = []
    probe = ks._probe

    def spy(joint_rad):
        checked.append(scene.torso.joint_rad_to_motor_deg(joint_rad))
        return probe(joint_rad)

    ks._probe = spy
    q0 = scene.torso.rest_motors_deg.copy()
    q1 = q0.copy()
    q1[LEFT] = -60.0  # left arm swings forward through free space
    s, depth = dense_depths(scene, q0, q1, n=101)
    assert not depth.any()
    assert ks.sweep(q0, q1).reason == "target"
    travel = []
    for a, b in zip(checked, checked[1:]):
        scene.set_configuration(a)
        pa = taxels_world(scene)
        scene.set_configuration(b)
        travel.append(float(np.linalg.norm(taxels_world(scene) - pa, axis=1).max()))
    assert max(travel) <= CONFIG.sweep_step * 1.05, f"taxels moved {max(travel):.3f} m"


def new_contact_s(scene, q0, q1, s) -> float:
    """First s of `s` (sorted) where a link pair that was apart at q0 penetrates (inf: none),
    each configuration queried in a fresh contact state (no manifold left from the last)."""

    def penetrating(q):
        scene.set_configuration(scene.torso.rest_motors_deg)
        scene.contact_distances()
        scene.set_configuration(q)
        return penetrating_pairs(scene)

    before = {tuple(sorted(p)) for p in penetrating(q0)}
    for x in s:
        if {tuple(sorted(p)) for p in penetrating(q0 + x * (q1 - q0))} - before:
            return float(x)
    return np.inf


def test_certified_sweep_misses_no_contact_of_a_dense_scan(any_scene):
    """Random moves of the walk: where the sweep reaches its target, a dense scan of the
    segment finds no new contact; where it stops, none before the stop (no contact is jumped
    over, none is found late)."""
    scene = any_scene
    ks = sampler(scene, seed=11)
    ks.reset()
    proposed = []
    walk_next = ks.walk.next_targets

    def spy(clip):
        proposed.append(walk_next(clip).copy())
        return proposed[-1]

    ks.walk.next_targets = spy
    grid = np.linspace(0.0, 1.0, 161)[1:]
    stops = 0
    for _ in range(40):
        q0 = ks.current.copy()
        redrawn = ks.redrawn
        result = ks.next_sample()
        if ks.redrawn != redrawn or (ks.walk.moves % ks.walk.config.restart_every) == 0:
            continue  # a restart jumps, it does not sweep
        q1 = proposed[-1]
        first = new_contact_s(scene, q0, q1, grid)
        if result.reason == "target":
            assert first == np.inf, f"the sweep reached its target across a contact at s={first}"
        else:
            stops += 1
            # the stop may precede the scan's first contact (a graze between grid points)
            # but never follow it by more than a grid step
            assert result.s <= first + 1.0 / 160 + 1e-9, (result.s, first)
        scene.set_configuration(result.motors_deg)  # back where the walk stands
        ks._last_query = None
    assert stops >= 3


@pytest.mark.parametrize("hand_joints", ["none", "spread"])
def test_proxies_bound_pybullet_from_below(hand_joints):
    """At random configurations (each from a fresh contact state), every link pair PyBullet
    reports is one the proxies check; where PyBullet sees the pair apart their bound is below
    its distance, and where it sees them touch the proxies overlap too (what certifies that no
    contact is missed). Penetration depths are PyBullet's own, checked at each probe."""
    scene = make_scene(hand_joints)
    try:
        proxies = KinematicSampler(
            scene, CONFIG, RandomStepConfig(), np.random.default_rng(0)
        ).proxies
        rng = np.random.default_rng(5)
        rest = scene.torso.rest_motors_deg
        checked = 0
        for _ in range(250):
            q = scene.torso.clip_motors(rest + rng.uniform(-60.0, 60.0, rest.shape))
            scene.set_configuration(rest)
            scene.contact_distances()
            scene.set_configuration(q)
            ids, distance = scene.contact_distances()
            bounds = proxies.pair_bounds(scene.torso.motor_to_joint_rad(q))
            pair = proxies.pair_index[ids[:, 2] + 1, ids[:, 3] + 1]
            assert (pair >= 0).all(), "PyBullet checks a pair the proxies do not"
            for p, d in zip(pair.tolist(), distance.tolist()):
                assert bounds[p] <= max(d, 0.0) + 1e-7, (proxies.pairs[p], bounds[p], d)
                checked += d >= 0.0
        assert checked > 50
    finally:
        scene.close()


def test_motion_bounds_hold_along_random_segments(any_scene):
    """Per link pair, rho bounds the speed of the two links' points relative to their common
    ancestor link, summed over both (so the Lipschitz constant of their distance), and the
    curvature their acceleration (eq. M); measured by finite differences of the forward
    kinematics at points of every shape (centres and ends)."""
    scene = any_scene
    proxies = sampler(scene).proxies
    tb = proxies.tables
    n = proxies.n_links

    def path(slot):
        out = []
        while slot != n:
            out.append(int(slot))
            slot = tb.parent[slot]
        return out[::-1]

    points = {}  # per link slot: points of its shapes (link frame)
    for k in range(len(tb.shape_link)):
        axis = tb.shape_r[k][:, 2] * tb.shape_half[k][2]
        points.setdefault(int(tb.shape_link[k]), []).extend(
            [tb.shape_t[k], tb.shape_t[k] + axis, tb.shape_t[k] - axis]
        )
    rng = np.random.default_rng(2)
    rest = scene.torso.rest_motors_deg
    h = 1e-3
    for _ in range(4):
        q0 = scene.torso.clip_motors(rest + rng.uniform(-40.0, 40.0, rest.shape))
        q1 = scene.torso.clip_motors(q0 + rng.uniform(-30.0, 30.0, rest.shape))
        j0 = scene.torso.motor_to_joint_rad(q0)
        dj = scene.torso.motor_to_joint_rad(q1) - j0
        rho, curvature = proxies.pair_rates(dj)
        for s in (0.25, 0.75):
            poses = [proxies.forward(j0 + (s + k * h) * dj) for k in (-1, 0, 1)]
            for p in range(proxies.n_pairs):
                a, b = int(tb.pair_a[p]), int(tb.pair_b[p])
                common = [x for x, y in zip(path(a), path(b)) if x == y]
                anc = common[-1] if common else n
                speed = acceleration = 0.0
                for slot in (a, b):
                    if slot == n:
                        continue
                    v_max = a_max = 0.0
                    for c in points.get(slot, []):
                        x = [r[anc].T @ (r[slot] @ c + t[slot] - t[anc]) for r, t in poses]
                        v_max = max(v_max, np.linalg.norm(x[2] - x[0]) / (2 * h))
                        a_max = max(a_max, np.linalg.norm(x[2] - 2 * x[1] + x[0]) / h**2)
                    speed += v_max
                    acceleration += a_max
                assert speed <= rho[p] * 1.001 + 1e-9, (proxies.pairs[p], speed, rho[p])
                assert acceleration <= curvature[p] * 1.01 + 1e-6, (
                    proxies.pairs[p],
                    acceleration,
                    curvature[p],
                )
