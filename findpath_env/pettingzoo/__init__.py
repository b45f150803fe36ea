"""PettingZoo environments of both systems: one agent per object / robot.

``two_point_v0`` (agents ``object_0``, ``object_1``) and ``two_arm_v0`` (``robot_0``,
``robot_1``), each with ``env()`` (AEC), ``parallel_env()`` (native parallel) and ``raw_env``,
over the same core, scenarios and safety checks as the Gymnasium envs
(:mod:`findpath_env.pettingzoo.base` documents rewards, terminations and the rule for an agent
that arrives first); :class:`AgentExpert` is one agent's half of the paper's control law.
"""

from findpath_env.pettingzoo import two_arm_v0, two_point_v0
from findpath_env.pettingzoo.expert import AgentExpert

__all__ = ["AgentExpert", "two_arm_v0", "two_point_v0"]
