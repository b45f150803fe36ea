r"""``two_point_v0``: the two point masses of ``FindPath2Point-v0`` (paper §3) as two agents.

| | |
|---|---|
| Import | ``from findpath_env.pettingzoo import two_point_v0`` |
| Agents | ``object_0`` (object 1 of the paper, state ``x``), ``object_1`` (object 2, ``y``) |
| Action | ``Box(-1, 1, (2,), float32)``: own accelerations ``(u1, u2)`` / ``(v1, v2)`` divided by the scenario's ``control_bound`` (150 on the paper examples) |
| Observation | ``Box(-1000, 1000, (14,), float32)``: the Gymnasium observation from the agent's side |
| State | ``Box(-1000, 1000, (14,), float32)``: the Gymnasium observation |
| Parallel API | yes (native); ``env()`` is PettingZoo's AEC conversion of it |

Observation of agent ``k`` (own = its object, other = the other object; velocities absolute,
positions relative, so the randomised targets are part of it and the task is Markov):

| Num | Observation |
|-----|-------------|
| 0, 1 | own position relative to own target |
| 2, 3 | own velocity |
| 4, 5 | other's position relative to the other's target |
| 6, 7 | other's velocity |
| 8, 9 | own position relative to the other's target (own fixed antitarget) |
| 10, 11 | other's position relative to own target |
| 12, 13 | other's position relative to own (own moving antitarget) |

Rewards, terminations (and what an agent that arrives first does), info and bad input:
:mod:`findpath_env.pettingzoo.base`. Dynamics, scenarios, safety checks, success criterion and
rendering are ``FindPath2Point-v0``'s (:mod:`findpath_env.envs.point`).

Arguments::

    two_point_v0.parallel_env(scenario="random", local_ratio=0.5, arrived_agents="expert",
                              remove_arrived=False, max_cycles=None, frame_skip=None,
                              expert_in_the_loop=False, residual_scale=1.0,
                              success_tolerance=None, success_speed=None, reward=None,
                              render_mode=None)

``scenario``: ``"random"``, ``"example1"``, ``"example2"`` or a YAML path, as ``FindPath2Point-v0``.
The per-agent expert is :class:`findpath_env.pettingzoo.AgentExpert`.
"""

from __future__ import annotations

from findpath_env.envs.point import FindPath2PointEnv
from findpath_env.pettingzoo.base import define_module

__all__ = ["TwoPointParallelEnv", "env", "parallel_env", "raw_env"]

TwoPointParallelEnv, raw_env, env, parallel_env = define_module(
    "two_point_v0", FindPath2PointEnv, "object", __name__, __doc__)
