"""Gymnasium environments of the tool-use world (the optional extra `pip install 'macob[rl]'`).

Importing `macob.gym` registers (Gymnasium 1.x has no entry-point plugins), as
gymnasium-robotics registers its goal tasks (a TimeLimit of `max_episode_steps`, a `...Dense`
id beside each sparse one):

    macob/ToolArmMovement-v0     one step = one movement (12 DMP parameters), 2-D, backend
                                 "reference" (default) or "mujoco"; 10 movements
    macob/ToolArmMovement3D-v0   the same in the 3-D scene (15 parameters, MuJoCo)
    macob/ToolArm-v0             one step = one control step (joint targets and gripper), MuJoCo;
                                 50 control steps
    macob/ToolArm3D-v0           the same in the 3-D scene
    macob/<name>Dense-v0         each of the four with reward_type="dense"

    import gymnasium as gym
    import macob.gym
    env = gym.make("macob/ToolArmMovement-v0", object="hookloop1")

All are goal-conditioned in gymnasium-robotics' convention (`macob.gym.goal_env`); see
docs/rl.md (the ids, the ladder of targets, the version history).
"""

import gymnasium

from macob.gym.control import ToolArmEnv
from macob.gym.goal_env import GoalEnv
from macob.gym.movement import ToolArmMovementEnv

# name: entry point, keyword arguments, max_episode_steps (movements or control steps)
FAMILIES = {
    "ToolArmMovement": ("macob.gym.movement:ToolArmMovementEnv", {}, 10),
    "ToolArmMovement3D": (
        "macob.gym.movement:ToolArmMovementEnv",
        {"backend": "mujoco", "scene": "tool_arm_3d"},
        10,
    ),
    "ToolArm": ("macob.gym.control:ToolArmEnv", {}, 50),
    "ToolArm3D": ("macob.gym.control:ToolArmEnv", {"scene": "tool_arm_3d"}, 50),
}


def reward_threshold(max_episode_steps: int) -> float:
    """A sparse id's return when solved: the goal held over the episode's last fifth."""
    return -float(max_episode_steps - max_episode_steps // 5)


IDS: dict[str, tuple[str, dict[str, str], int, float | None]] = {}
for _name, (_entry_point, _kwargs, _steps) in FAMILIES.items():
    IDS[f"macob/{_name}-v0"] = (
        _entry_point,
        _kwargs | {"reward_type": "sparse"},
        _steps,
        reward_threshold(_steps),
    )
    IDS[f"macob/{_name}Dense-v0"] = (_entry_point, _kwargs | {"reward_type": "dense"}, _steps, None)

for _id, (_entry_point, _kwargs, _steps, _threshold) in IDS.items():
    gymnasium.register(
        id=_id,
        entry_point=_entry_point,
        kwargs=_kwargs,
        max_episode_steps=_steps,
        reward_threshold=_threshold,
    )

__all__ = ["FAMILIES", "IDS", "GoalEnv", "ToolArmEnv", "ToolArmMovementEnv", "reward_threshold"]
