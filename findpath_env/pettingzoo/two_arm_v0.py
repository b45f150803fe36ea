r"""``two_arm_v0``: the two revolute-prismatic arms of ``FindPath2Arm-v0`` (paper §4) as two agents.

| | |
|---|---|
| Import | ``from findpath_env.pettingzoo import two_arm_v0`` |
| Agents | ``robot_0`` (robot 1 of the paper, state ``x``, base ``b1``), ``robot_1`` (robot 2, ``y``, ``b2``) |
| Action | ``Box(-1, 1, (2,), float32)``: own torque and linear force ``(u1, u2)`` / ``(v1, v2)`` divided by the scenario's ``control_bound`` (15 N m, 3 N on the paper examples) |
| Observation | ``Box(-10, 10, (24,), float32)``: the Gymnasium observation from the agent's side |
| State | ``Box(-10, 10, (24,), float32)``: the Gymnasium observation |
| Parallel API | yes (native); ``env()`` is PettingZoo's AEC conversion of it |

Observation of agent ``k`` (own = its robot, other = the other robot; P_k its gripper):

| Num | Observation |
|-----|-------------|
| 0-4 | own joints: cos and sin of the angle, angular speed, extension, its rate |
| 5-9 | other's joints, likewise |
| 10, 11 | own gripper relative to own target |
| 12, 13 | other's gripper relative to the other's target |
| 14, 15 | own gripper relative to the other's target (own fixed antitarget) |
| 16, 17 | other's gripper relative to own target |
| 18, 19 | own gripper relative to the other's base (own fixed antitarget) |
| 20, 21 | other's gripper relative to own base |
| 22, 23 | other's gripper relative to own gripper |

Rewards, terminations (and what an agent that arrives first does), info and bad input:
:mod:`findpath_env.pettingzoo.base`. Dynamics, saturation, scenarios, safety checks (gripper vs
base, gripper vs link, link vs link, joint and speed limits), success criterion and rendering are
``FindPath2Arm-v0``'s (:mod:`findpath_env.envs.arm`).

Arguments: as :mod:`findpath_env.pettingzoo.two_point_v0`; ``scenario`` is ``"random"``,
``"example3"``, ``"example4"`` or a YAML path.
"""

from __future__ import annotations

from findpath_env.envs.arm import FindPath2ArmEnv
from findpath_env.pettingzoo.base import define_module

__all__ = ["TwoArmParallelEnv", "env", "parallel_env", "raw_env"]

TwoArmParallelEnv, raw_env, env, parallel_env = define_module(
    "two_arm_v0", FindPath2ArmEnv, "robot", __name__, __doc__)
