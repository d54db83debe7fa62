"""Gymnasium environments of the tool-use world (the optional extra `pip install 'macob[rl]'`).

Importing `macob.gym` registers (Gymnasium 1.x has no entry-point plugins):

    macob/ToolArmMovement-v0     one step = one movement (12 DMP parameters), 2-D, backend
                                 "reference" (default) or "mujoco"
    macob/ToolArmMovement3D-v0   the same in the 3-D scene (15 parameters, MuJoCo)
    macob/ToolArm-v0             one step = one control step (joint targets and gripper), MuJoCo
    macob/ToolArm3D-v0           the same in the 3-D scene

    import gymnasium as gym
    import macob.gym
    env = gym.make("macob/ToolArmMovement-v0", object="hookloop1", reward_type="dense")

All are goal-conditioned in gymnasium-robotics' convention (`macob.gym.goal_env`); see
docs/rl.md.
"""

import gymnasium

from macob.gym.control import ToolArmEnv
from macob.gym.goal_env import GoalEnv
from macob.gym.movement import ToolArmMovementEnv

IDS = {
    "macob/ToolArmMovement-v0": ("macob.gym.movement:ToolArmMovementEnv", {}),
    "macob/ToolArmMovement3D-v0": ("macob.gym.movement:ToolArmMovementEnv",
                                   {"backend": "mujoco", "scene": "tool_arm_3d"}),
    "macob/ToolArm-v0": ("macob.gym.control:ToolArmEnv", {}),
    "macob/ToolArm3D-v0": ("macob.gym.control:ToolArmEnv", {"scene": "tool_arm_3d"}),
}

for _id, (_entry_point, _kwargs) in IDS.items():
    gymnasium.register(id=_id, entry_point=_entry_point, kwargs=_kwargs)

__all__ = ["IDS", "GoalEnv", "ToolArmEnv", "ToolArmMovementEnv"]
