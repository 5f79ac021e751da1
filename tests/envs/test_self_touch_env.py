"""SelfTouchEnv: Gymnasium API, determinism, self-touch reward, one scene shared with babbling."""

from __future__ import annotations

import importlib
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import devrobot.envs
from devrobot.config import RandomStepConfig
from devrobot.control.babbling import ARM_OFFSET, RandomStepBabbler
from devrobot.envs.self_touch import SelfTouchEnv
from devrobot.icub import ARM_MOTORS, SKIN_PARTS

pytestmark = pytest.mark.physics

# Both arms forward and inward from the babbling hold pose: the hands meet in front of the chest.
HANDS_TOGETHER_DEG = {"shoulder_yaw": 45.0, "elbow": 95.0, "shoulder_pitch": -20.0,
                      "shoulder_roll": 30.0}  # fmt: skip


@pytest.fixture
def env():
    environment = SelfTouchEnv(episode_steps=50, render_mode="rgb_array")
    try:
        yield environment
    finally:
        environment.close()


def hands_together_targets(env: SelfTouchEnv) -> np.ndarray:
    targets = env.scene.torso.rest_motors_deg.copy()
    for offset in ARM_OFFSET.values():
        for motor, angle in HANDS_TOGETHER_DEG.items():
            targets[offset + ARM_MOTORS.index(motor)] = angle
    return targets


def scripted_actions(env: SelfTouchEnv, n_steps: int, seed: int) -> np.ndarray:
    """Hands-together targets with a small random wobble (so contacts and noise both occur)."""
    rng = np.random.default_rng(seed)
    wobble = rng.uniform(-3.0, 3.0, size=(n_steps, env.scene.n_motors))
    return (hands_together_targets(env) + wobble).astype(np.float32)


def test_check_env_passes_with_only_the_action_scale_advice():
    made = gymnasium.make("devrobot/SelfTouch-v0", episode_steps=50)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(made.unwrapped)
    finally:
        made.close()
    messages = [str(w.message) for w in caught]
    unexpected = [m for m in messages if "symmetric and normalized space" not in m]
    assert not unexpected, unexpected


def test_registration_is_idempotent():
    importlib.reload(devrobot.envs)
    importlib.reload(devrobot.envs)
    assert gymnasium.spec("devrobot/SelfTouch-v0").entry_point == (
        "devrobot.envs.self_touch:SelfTouchEnv"
    )


def test_spaces_match_the_scene(env):
    limits = env.scene.torso.motor_limits_deg
    assert env.action_space.shape == (35,)
    assert env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, limits[:, 0].astype(np.float32))
    np.testing.assert_array_equal(env.action_space.high, limits[:, 1].astype(np.float32))
    sizes = {key: space.shape for key, space in env.observation_space.spaces.items()}
    assert sizes == {
        "joints": (35,),
        "joint_velocities": (35,),
        "left_hand": (192,),
        "right_hand": (192,),
        "left_forearm": (384,),
        "right_forearm": (384,),
    }
    for part in SKIN_PARTS:
        assert env.observation_space[part].low.min() == 0.0
        assert env.observation_space[part].high.max() == 255.0


def test_same_seed_and_actions_give_identical_observations():
    first, second = SelfTouchEnv(), SelfTouchEnv()
    try:
        actions = scripted_actions(first, 60, seed=3)

        def rollout(environment: SelfTouchEnv, seed: int) -> list:
            observation, info = environment.reset(seed=seed)
            trajectory = [(observation, 0.0, info)]
            for action in actions:
                observation, reward, _, _, info = environment.step(action)
                trajectory.append((observation, reward, info))
            return trajectory

        run_a, run_b = rollout(first, 11), rollout(second, 11)
        run_again = rollout(first, 11)  # the restored state replays the fresh one bitwise
        run_other_seed = rollout(second, 12)
        assert sum(reward for _, reward, _ in run_a) > 0  # contacts, hence skin noise, happened
        for (obs_a, rew_a, info_a), (obs_b, rew_b, info_b), (obs_c, rew_c, info_c) in zip(
            run_a, run_b, run_again
        ):
            for key in obs_a:
                assert obs_a[key].tobytes() == obs_b[key].tobytes(), key
                assert obs_a[key].tobytes() == obs_c[key].tobytes(), key
            assert rew_a == rew_b == rew_c
            assert info_a == info_b == info_c
        skin_a = np.concatenate([obs[p] for obs, _, _ in run_a for p in SKIN_PARTS])
        skin_other = np.concatenate([obs[p] for obs, _, _ in run_other_seed for p in SKIN_PARTS])
        assert not np.array_equal(skin_a, skin_other)  # the seed drives the skin noise
    finally:
        first.close()
        second.close()


def test_bringing_the_hands_together_is_felt_and_rewarded():
    env = SelfTouchEnv(episode_steps=400)  # the arms need ~1.5 s to get there from rest
    try:
        _hands_together_episode(env)
    finally:
        env.close()


def _hands_together_episode(env):
    steps = 200
    observation, info = env.reset(seed=0)
    assert all(not observation[p].any() for p in SKIN_PARTS)  # rest pose: nothing touches
    assert info["touched_part_pairs"] == []
    action = hands_together_targets(env).astype(np.float32)
    rewards, previous = [], None
    for _ in range(steps):
        observation, reward, terminated, truncated, info = env.step(action)
        assert observation in env.observation_space
        assert all(np.isfinite(v).all() for v in observation.values())
        if previous is not None:
            assert not any(np.shares_memory(observation[k], previous[k]) for k in observation)
        previous = observation
        chips = info["chips_touched"]
        assert set(chips) == set(SKIN_PARTS)
        assert all(isinstance(c, bool) for part in chips.values() for c in part)
        assert reward == sum(sum(part) for part in chips.values())
        assert not terminated and not truncated
        rewards.append(reward)
    assert max(rewards) > 0
    assert observation["left_hand"].any() and observation["right_hand"].any()
    assert ["left_hand", "right_hand"] in info["touched_part_pairs"]
    assert info["touched_part_pairs"] == sorted(info["touched_part_pairs"])
    assert info["time"] == pytest.approx(steps * env.control_dt)


def test_babbler_drives_the_env_scene_then_step_still_works(env):
    env.reset(seed=1)
    babbler = RandomStepBabbler(RandomStepConfig(), np.random.default_rng(1))
    babbler.reset(env.scene)
    for _ in range(120):
        babbler.update(env.scene)
        env.scene.advance(1)
    assert env.scene.time == pytest.approx(120 * env.control_dt)
    observation, reward, _, _, info = env.step(babbler.targets.astype(np.float32))
    assert observation in env.observation_space
    assert info["time"] == pytest.approx(121 * env.control_dt)
    assert reward >= 0.0
    encoders = env.scene.motor_state()[0].astype(np.float32)
    np.testing.assert_allclose(observation["joints"], encoders, atol=1e-4)


def test_truncates_after_episode_steps_and_never_terminates():
    environment = SelfTouchEnv(episode_steps=3)
    try:
        environment.reset(seed=0)
        rest = environment.scene.torso.rest_motors_deg.astype(np.float32)
        flags = [environment.step(rest)[2:4] for _ in range(3)]
        assert flags == [(False, False), (False, False), (False, True)]
        environment.reset()
        assert environment.step(rest)[3] is False
    finally:
        environment.close()


def test_reset_options_start_from_a_configuration(env):
    motors = hands_together_targets(env)
    motors[ARM_OFFSET["left"] + ARM_MOTORS.index("shoulder_yaw")] = 30.0
    observation, _ = env.reset(seed=0, options={"motors": motors})
    free = ~env.scene.torso.locked_motor_mask
    np.testing.assert_allclose(observation["joints"][free], motors[free], atol=1e-3)
    # Held there: one step without a new target barely moves the arms.
    after, *_ = env.step(observation["joints"])
    assert np.abs(after["joints"][free] - motors[free]).max() < 5.0
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"pose": motors})
    with pytest.raises(ValueError, match="shape"):
        env.reset(options={"motors": motors[:10]})


def test_actions_are_clipped_and_bad_actions_rejected(env):
    env.reset(seed=0)
    far = np.full(35, 1.0e4, dtype=np.float32)
    observation, *_ = env.step(far)
    assert observation in env.observation_space
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(35, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(34, dtype=np.float32))


def test_render_shows_the_robot(env):
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (240, 320, 3)
    assert image.dtype == np.uint8
    background = image[0, 0]
    robot_pixels = np.any(image != background, axis=2).mean()
    assert 0.05 < robot_pixels < 0.9
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 20
    headless = SelfTouchEnv()
    try:
        assert headless.render() is None
    finally:
        headless.close()
