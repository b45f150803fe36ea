"""PettingZoo environments of both systems: one agent per object / robot.

``two_point_v0`` (agents ``object_0``, ``object_1``), ``two_arm_v0`` (``robot_0``,
``robot_1``) and ``n_point_v0`` (``object_0`` .. ``object_{N-1}``, N = 2..8), each with ``env()`` (AEC), ``parallel_env()`` (native parallel) and ``raw_env``,
over the same core, scenarios and safety checks as the Gymnasium envs
(:mod:`findpath_env.pettingzoo.base` documents rewards, terminations and the rule for an agent
that arrives first); :class:`AgentExpert` is one agent's half of the paper's control law.
:func:`module_of` finds the module of any registered system, building one for a system folder
that brings none.
"""

from findpath_env.pettingzoo import n_point_v0, two_arm_v0, two_point_v0
from findpath_env.pettingzoo.expert import AgentExpert
from findpath_env.pettingzoo.from_spec import module_of

__all__ = ["AgentExpert", "module_of", "n_point_v0", "two_arm_v0", "two_point_v0"]
