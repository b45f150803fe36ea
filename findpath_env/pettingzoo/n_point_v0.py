r"""``n_point_v0``: the N point masses of ``FindPathNPoint-v0`` (N = 2..8) as N agents.

| | |
|---|---|
| Import | ``from findpath_env.pettingzoo import n_point_v0`` |
| Agents | ``object_0`` .. ``object_{N-1}`` (``num_objects=N``, default 4) |
| Action | ``Box(-1, 1, (2,), float32)``: own accelerations divided by the distribution's ``control_bound`` (15) |
| Observation | ``Box(-1000, 1000, (6N - 2,), float32)``: the agent's own view (block ``k`` of the Gymnasium observation) |
| State | ``Box(-1000, 1000, (N (6N - 2),), float32)``: the Gymnasium observation (every view) |
| Parallel API | yes (native); ``env()`` is PettingZoo's AEC conversion of it |

Observation of agent ``k`` (``FindPathNPoint-v0``'s view ``k``, :mod:`findpath_env.envs.npoint`):

| Num | Observation |
|-----|-------------|
| 0, 1 | own position relative to own target |
| 2, 3 | own velocity |
| ``4 + 6 (m - 1)`` + 0, 1 | position of object ``j = (k + m) mod N`` relative to own (a moving antitarget) |
| + 2, 3 | its velocity relative to own |
| + 4, 5 | own position relative to ``j``'s target (a fixed antitarget) |

for ``m = 1 .. N - 1``: the others in cyclic order after the agent, so a policy shared by all
agents sees every agent's scene the same way. The view determines the whole scene (it is Markov).

Rewards, terminations (and what an agent that arrives first does), info and bad input:
:mod:`findpath_env.pettingzoo.base` (the shared term is the N-object Liapunov shaping; each
agent's own term its own distance and control cost). Dynamics, scenarios, safety checks, success
criterion and rendering are ``FindPathNPoint-v0``'s.

Arguments: as :mod:`findpath_env.pettingzoo.two_point_v0`, plus ``num_objects`` (an integer in
2..8); ``scenario`` is ``"random"``, a mapping or YAML path of overrides of
``configs/scenarios/npoint_random.yaml``, or an ``NPointDistribution``.
"""

from __future__ import annotations

from findpath_env.envs.npoint import FindPathNPointEnv
from findpath_env.pettingzoo.base import define_module

__all__ = ["NPointParallelEnv", "env", "parallel_env", "raw_env"]

NPointParallelEnv, raw_env, env, parallel_env = define_module(
    "n_point_v0", FindPathNPointEnv, "object", __name__, __doc__,
    centralised_kwargs=("num_objects", "dim"))
