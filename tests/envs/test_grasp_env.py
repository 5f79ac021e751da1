"""GraspEnv: Gymnasium API, determinism, both action kinds, dropping vs holding under tilt."""

from __future__ import annotations

import importlib
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, env_render_passive_checker

import devrobot.envs
from devrobot.control.ligand import finger_commands
from devrobot.envs.grasp import (
    CONTRACT,
    DROP_PENALTY,
    EXTEND,
    HOLD,
    PALM_RADIUS_M,
    GraspEnv,
)

pytestmark = pytest.mark.physics


@pytest.fixture
def env():
    environment = GraspEnv(episode_steps=100)
    try:
        yield environment
    finally:
        environment.close()


@pytest.fixture
def finger_env():
    environment = GraspEnv(action="fingers", episode_steps=100)
    try:
        yield environment
    finally:
        environment.close()


def hold_action(env: GraspEnv) -> np.ndarray:
    """The servo targets the hand has now (servo mode): nothing moves on purpose."""
    return np.array(list(env.scene.hand.servo_targets_deg().values()), dtype=np.float32)


def close_all_action(env: GraspEnv) -> np.ndarray:
    """Every flexor wound fully, every extensor paid out fully (servo mode)."""
    action = hold_action(env)
    for k, servo in enumerate(env.scene.model.servos):
        if servo.name.endswith("_flexor"):
            action[k] = servo.range_deg[1]
        elif servo.name.endswith("_extensor"):
            action[k] = servo.range_deg[0]
    return action


@pytest.mark.parametrize("action", ["servos", "fingers"])
def test_check_env_passes_with_only_the_action_scale_advice(action):
    made = gymnasium.make("devrobot/Grasp-v0", action=action, episode_steps=20)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            # The declared "human" mode opens a PyBullet GUI window: no display here, so the
            # render modes are checked by test_rgb_render_shows_the_hand_and_object instead.
            check_env(made.unwrapped, skip_render_check=True)
    finally:
        made.close()
    messages = [str(w.message) for w in caught]
    unexpected = [m for m in messages if "symmetric and normalized space" not in m]
    assert not unexpected, unexpected


def test_registration_is_idempotent():
    importlib.reload(devrobot.envs)
    importlib.reload(devrobot.envs)
    assert gymnasium.spec("devrobot/Grasp-v0").entry_point == "devrobot.envs.grasp:GraspEnv"
    assert gymnasium.spec("devrobot/SelfTouch-v0").entry_point.endswith(":SelfTouchEnv")


def test_spaces_match_the_hand(env, finger_env):
    model = env.scene.model
    ranges = np.array([s.range_deg for s in model.servos], dtype=np.float32)
    assert env.action_space.shape == (13,)
    assert env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, ranges[:, 0])
    np.testing.assert_array_equal(env.action_space.high, ranges[:, 1])
    assert finger_env.action_space == gymnasium.spaces.MultiDiscrete([3] * 5, start=[-1] * 5)
    assert [f.name for f in model.fingers] == ["thumb", "index", "middle", "ring", "little"]
    space = env.observation_space
    assert {k: s.shape for k, s in space.spaces.items()} == {
        "bend": (5,),
        "pressure": (15,),
        "servo_angles": (13,),
        "object_in_palm": (1,),
    }
    assert all(s.dtype == np.float32 for s in space.spaces.values())
    assert (space["bend"].low == 0).all() and (space["bend"].high == 90).all()
    assert (space["pressure"].low == 0).all() and (space["pressure"].high == 1023).all()
    assert (space["servo_angles"].low < ranges[:, 0]).all()
    assert (space["servo_angles"].high > ranges[:, 1]).all()
    flat = gymnasium.wrappers.FlattenObservation(env)
    assert flat.observation_space.shape == (34,)


def test_same_seed_and_actions_give_identical_observations():
    kwargs = {"objects": ["sphere-60", "cylinder-50"], "offset_range_m": 0.01}
    first, second = GraspEnv(**kwargs), GraspEnv(**kwargs)
    try:
        closing = close_all_action(first)
        rng = np.random.default_rng(5)  # the flexors wind up in random amounts, the rest held
        actions = [closing * rng.uniform(0.3, 1.0, 13).astype(np.float32) for _ in range(25)]

        def rollout(environment: GraspEnv, seed: int) -> list:
            observation, info = environment.reset(seed=seed)
            trajectory = [(observation, 0.0, info)]
            for action in actions:
                observation, reward, terminated, _, info = environment.step(action)
                trajectory.append((observation, reward, info))
                if terminated:
                    break
            return trajectory

        run_a, run_b = rollout(first, 21), rollout(second, 21)
        run_again = rollout(first, 21)  # the restored world replays the fresh one bitwise
        run_other_seed = rollout(second, 22)
        assert len(run_a) == len(run_b) == len(run_again)
        assert sum(reward for _, reward, _ in run_a) > 0  # the fingers pressed on the object
        for (obs_a, rew_a, info_a), (obs_b, rew_b, info_b), (obs_c, rew_c, info_c) in zip(
            run_a, run_b, run_again
        ):
            for key in obs_a:
                assert obs_a[key].tobytes() == obs_b[key].tobytes(), key
                assert obs_a[key].tobytes() == obs_c[key].tobytes(), key
            assert rew_a == rew_b == rew_c
            assert info_a == info_b == info_c
        pressure_a = np.concatenate([obs["pressure"] for obs, _, _ in run_a])
        pressure_other = np.concatenate([obs["pressure"] for obs, _, _ in run_other_seed])
        assert not np.array_equal(pressure_a[:15], pressure_other[:15])  # seed: offset, noise
    finally:
        first.close()
        second.close()


def test_reset_draws_the_object_and_offset_from_the_seed():
    environment = GraspEnv(objects=["sphere-60", "cylinder-50", "box-45x45x45"],
                           offset_range_m=0.01, settle_steps=0)  # fmt: skip
    try:
        drawn = {environment.reset(seed=seed)[1]["object"] for seed in range(12)}
        assert drawn == {"sphere-60", "cylinder-50", "box-45x45x45"}
        positions = [environment.reset(seed=seed)[1]["object_position"] for seed in (3, 4, 3)]
        assert positions[0] == positions[2] != positions[1]
        offset_x, offset_y = np.array(positions)[:, :2].T - environment.palm_centre[:2, None]
        assert np.abs(offset_x).max() <= 0.01 + 1e-6 and np.abs(offset_y).max() <= 0.01 + 1e-6
    finally:
        environment.close()


def test_closing_the_hand_gives_fresh_valid_observations_and_the_force_reward(env):
    observation, info = env.reset(seed=0)
    assert info["object"] == "sphere-60" and info["contact_links"] == ["palm"]
    assert observation["object_in_palm"][0] == 1.0
    assert observation["pressure"][0] > 100  # the palm FSR feels the object lying there
    assert (observation["bend"] < 5).all()
    action, previous, rewards = close_all_action(env), observation, []
    for _ in range(15):
        observation, reward, terminated, truncated, info = env.step(action)
        assert observation in env.observation_space
        assert all(np.isfinite(v).all() for v in observation.values())
        assert not any(np.shares_memory(observation[k], previous[k]) for k in observation)
        np.testing.assert_array_equal(observation["pressure"], np.rint(observation["pressure"]))
        forces = info["pad_forces"]
        fingers = [p for f in env.scene.model.fingers for p in f.pads]
        assert reward == pytest.approx(sum(min(forces[p], 10.0) for p in fingers))
        assert not terminated and not truncated
        previous = observation
        rewards.append(reward)
    assert rewards[0] == 0.0 and min(rewards[-5:]) > 1.0  # open: no finger touches; closed: all
    assert (observation["bend"] > 40).all()
    tips = {f"{f}_distal" for f in ("thumb", "index", "middle", "ring")}
    assert tips <= set(info["contact_links"])
    assert info["object_contacts"] == len(info["contact_links"])
    assert info["time"] == pytest.approx(0.4 + 15 * env.control_dt)  # 5 settling steps first


def test_open_hand_drops_the_object_when_tilted(env):
    env.reset(seed=0)
    hold = hold_action(env)
    for k in range(30):
        env.scene.hand.set_tilt(min(30.0, 3.0 * (k + 1)))
        observation, reward, terminated, truncated, info = env.step(hold)
        if terminated:
            break
    assert terminated and not truncated
    assert observation["object_in_palm"][0] == 0.0
    fingers = [p for f in env.scene.model.fingers for p in f.pads]
    pressed = sum(min(info["pad_forces"][p], 10.0) for p in fingers)  # it rolled over them
    assert reward == pytest.approx(pressed - DROP_PENALTY)
    where = np.array(info["object_position"])
    assert np.linalg.norm(where - env.palm_centre) > PALM_RADIUS_M or where[2] < 0
    env.reset(seed=0)
    result = env.tilt_test()
    assert not result.held and result.held_s < 1.0 and result.final_displacement_m > 0.1


def test_closed_hand_holds_the_object_through_the_tilt_test(env):
    env.reset(seed=0)
    action = close_all_action(env)
    for _ in range(15):
        env.step(action)
    result = env.tilt_test()
    assert result.held, result
    assert result.held_s == pytest.approx(35 * env.control_dt)  # ramp 10 + hold 25 steps
    assert result.final_displacement_m <= result.max_displacement_m < 0.02
    assert result.tilt_deg == pytest.approx(30.0, abs=1.0)
    assert env.elapsed_steps == 15  # the test runs outside the episode clock
    observation, *_ = env.step(action)  # still tilted, still holding
    assert observation["object_in_palm"][0] == 1.0
    env.reset(seed=0)
    assert env._palm_tilt_deg() == pytest.approx(0.0, abs=0.5)  # reset levels the palm
    env.reset(options={"object": None})
    with pytest.raises(RuntimeError, match="needs an object"):
        env.tilt_test()


def test_finger_commands_close_hold_and_reopen(finger_env):
    env = finger_env
    env.reset(seed=2)
    step, ratio = env.finger_step_deg, env.extensor_ratio
    open_targets = env.scene.hand.servo_targets_deg()
    contract_all = finger_commands(np.tile([1, 0], 5))  # every contract neuron fires
    assert contract_all in env.action_space
    for _ in range(3):
        env.step(contract_all)
    after_contract = env.scene.hand.servo_targets_deg()
    for finger in env.scene.model.fingers:  # flexor +3 steps, extensor -0.45 x that
        flexor, extensor = finger.flexors[0], finger.extensors[0]
        assert after_contract[flexor] == pytest.approx(open_targets[flexor] + 3 * step)
        assert after_contract[extensor] == pytest.approx(open_targets[extensor] - 3 * ratio * step)
    env.step(finger_commands(np.ones(10, int)))  # both neurons of every finger: hold
    assert env.scene.hand.servo_targets_deg() == after_contract
    for _ in range(3):
        env.step(np.full(5, EXTEND))
    reopened = env.scene.hand.servo_targets_deg()
    assert reopened == pytest.approx(open_targets)
    env.step(np.array([HOLD, CONTRACT, HOLD, HOLD, HOLD]))
    moved = {n for n, deg in env.scene.hand.servo_targets_deg().items() if deg != reopened[n]}
    assert moved == {"index_flexor", "index_extensor"}
    env.reset(seed=2)
    for _ in range(25):
        observation, reward, terminated, _, _ = env.step(np.full(5, CONTRACT))
        assert not terminated
    assert (observation["bend"] > 40).all() and reward > 1.0
    assert env.tilt_test().held


@pytest.mark.parametrize("limit_windup", [False, True])
def test_limit_windup_keeps_a_stalled_finger_ready_to_open(limit_windup):
    # small steps, so that an unlimited target winds up many steps beyond the stalled servo
    env = GraspEnv(action="fingers", limit_windup=limit_windup, finger_step_deg=12.0)
    try:
        env.reset(seed=2)
        names, step = env.servo_names, env.finger_step_deg
        flexors = [names.index(f.flexors[0]) for f in env.scene.model.fingers]
        for _ in range(25):
            angles_before = env.scene.hand.servo_angles_deg()
            observation, *_ = env.step(np.full(5, CONTRACT))
            targets = np.array(list(env.scene.hand.servo_targets_deg().values()))
            if limit_windup:
                assert (targets[flexors] <= angles_before[flexors] + step + 1e-9).all()
        angles = env.scene.hand.servo_angles_deg()
        assert (angles[flexors] < 200).all()  # the sphere stalls every flexor
        wound_up = targets[flexors] - angles[flexors]
        # limited: one step ahead of the angle before the last step (and its back-drive since)
        assert (wound_up > 4 * step).all() if not limit_windup else (wound_up < 2 * step).all()
        closed_bend = observation["bend"]
        for _ in range(5):
            observation, *_ = env.step(np.full(5, EXTEND))
        opened_by = closed_bend - observation["bend"]
        if limit_windup:
            assert opened_by.mean() > 8.0  # the fingers open at once
        else:
            assert np.abs(opened_by).max() < 3.0  # five extend steps only unwind the target
    finally:
        env.close()


def test_truncates_after_episode_steps():
    environment = GraspEnv(episode_steps=3, settle_steps=1)
    try:
        environment.reset(seed=0)
        hold = hold_action(environment)
        flags = [environment.step(hold)[2:4] for _ in range(3)]
        assert flags == [(False, False), (False, False), (False, True)]
        environment.reset()
        assert environment.step(hold)[3] is False
    finally:
        environment.close()


def test_reset_options_and_bad_input(env):
    observation, info = env.reset(seed=0, options={"object": None})
    assert info["object"] is None and observation["object_in_palm"][0] == 0.0
    _, reward, terminated, _, info = env.step(close_all_action(env))
    assert not terminated and reward == 0.0 and info["contact_links"] == []
    _, info = env.reset(seed=0, options={"object": "box-45x45x45", "offset": (0.01, -0.005)})
    assert info["object"] == "box-45x45x45"
    np.testing.assert_allclose(info["object_position"][:2], env.palm_centre[:2] + [0.01, -0.005],
                               atol=2e-3)  # fmt: skip
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"shape": "sphere"})
    with pytest.raises(ValueError, match="offset"):
        env.reset(options={"offset": (0.0, 0.0, 0.0)})
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(13, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(12, dtype=np.float32))
    observation, *_ = env.step(np.full(13, 1.0e4, dtype=np.float32))  # clipped to the ranges
    assert observation in env.observation_space
    assert max(env.scene.hand.servo_targets_deg().values()) == pytest.approx(240.0)
    with pytest.raises(ValueError, match="unknown object"):
        GraspEnv(objects="teapot")
    with pytest.raises(ValueError, match="action must be one of"):
        GraspEnv(action="torques")


def test_finger_actions_are_validated(finger_env):
    finger_env.reset(seed=0)
    with pytest.raises(ValueError, match="finger commands"):
        finger_env.step(np.array([0, 1, 2, 1, 1]))
    with pytest.raises(ValueError, match="finger commands"):
        finger_env.step(np.ones(4, dtype=int))


def orange_share(image: np.ndarray) -> float:
    """Share of the pixels in the orange of the plastic objects (`objects._COLOURS`)."""
    red, green, blue = (image[..., k].astype(int) for k in range(3))
    return float(((red - blue > 60) & (blue < 80)).mean())


def test_rgb_render_shows_the_hand_and_object():
    environment = GraspEnv(render_mode="rgb_array")
    try:
        environment.reset(seed=0)
        env_render_passive_checker(environment)
        image = environment.render()
        assert image.shape == (240, 320, 3) and image.dtype == np.uint8
        assert len(np.unique(image.reshape(-1, 3), axis=0)) > 20
        assert 0.01 < orange_share(image) < 0.3  # the plastic ball is in view
        environment.reset(seed=0, options={"object": None})
        assert orange_share(environment.render()) == 0.0
    finally:
        environment.close()
    headless = GraspEnv()
    try:
        assert headless.render() is None
    finally:
        headless.close()
