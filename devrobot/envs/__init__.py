"""Gymnasium environments built from `devrobot.sim` parts.

Importing this package registers them with Gymnasium (once, however often it is imported):
`gymnasium.make("devrobot/SelfTouch-v0")`, `gymnasium.make("devrobot/Grasp-v0")`.
"""

from __future__ import annotations

import gymnasium

SELF_TOUCH_ID = "devrobot/SelfTouch-v0"
GRASP_ID = "devrobot/Grasp-v0"

if SELF_TOUCH_ID not in gymnasium.registry:
    gymnasium.register(id=SELF_TOUCH_ID, entry_point="devrobot.envs.self_touch:SelfTouchEnv")

if GRASP_ID not in gymnasium.registry:
    gymnasium.register(id=GRASP_ID, entry_point="devrobot.envs.grasp:GraspEnv")

__all__ = ["GRASP_ID", "SELF_TOUCH_ID"]
