r"""The paper's Liapunov control law split between the two agents.

The control law of :mod:`findpath_env.systems` gives the four controls ``(u1, u2, v1, v2)`` from
the whole state: ``(u1, u2)`` drive object / robot 1, ``(v1, v2)`` object / robot 2, and each half
needs both agents' states (the moving antitargets couple them). :class:`AgentExpert` is agent
``k``'s half as a policy on agent ``k``'s own observation: it undoes the agent's view
(:meth:`findpath_env.systems.System.agent_observation`, which only permutes entries and flips signs,
so it is exact and its own inverse), decodes the state and the episode's targets as the
Gymnasium expert does (:meth:`findpath_env.systems.System.decode_observation`), evaluates the full law
and keeps the agent's two controls, normalised by the scenario's ``control_bound`` and clipped to
``[-1, 1]``. Both halves come from one evaluation of the same law on the same float32
observation, so **the two agents' experts together are the centralised expert**
(``agents.expert.LiapunovExpert``) bit for bit, also in zero-order hold (tested).

For N point masses (``n_point_v0``) agent ``k``'s view alone determines the scene
(:func:`findpath_env.systems.point_masses.npoint.decode_view`): ``actions`` (the system's
``agent_expert_actions``, as for two objects) decodes it with the objects
renumbered from ``k`` and keeps object ``k``'s two controls; ``from_centralised`` slices the
centralised expert (the two agree up to the float32 rounding of the two views).

In expert-in-the-loop mode the env itself evaluates the law in every RK4 stage and the action is
a residual; the expert's residual is zero.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class AgentExpert:
    """Agent ``agent``'s half of the Liapunov expert of a findpath PettingZoo env.

    :param env: a ``two_point_v0`` / ``two_arm_v0`` env (AEC or parallel, wrapped or not);
    :param agent: one of its ``possible_agents``.

    ``predict`` has Stable-Baselines3's signature, so the expert can stand in for a learned
    per-agent policy (``actions`` is the plain function).
    """

    def __init__(self, env: Any, agent: str):
        inner = env.unwrapped
        if not hasattr(inner, "centralised") or agent not in getattr(inner, "possible_agents", ()):
            raise ValueError(f"AgentExpert needs a findpath PettingZoo env and one of its agents, "
                             f"got {type(inner).__name__} and {agent!r}")
        central = inner.centralised
        self.agent = agent
        self.index = inner.possible_agents.index(agent)
        self.system_name: str = central.system_name
        self.system = central.system  # its maths on arrays: the law on decoded views
        self.expert_in_the_loop = bool(central.expert_in_the_loop)
        self.base_params = np.array(central.base_params, dtype=np.float64)
        self.control_bound = np.array(central.control_bound, dtype=np.float64)
        self.observation_space = inner.observation_space(agent)
        self.action_space = inner.action_space(agent)

    def actions(self, observations) -> np.ndarray:
        """Normalised actions ``(..., m)`` float32 (``m`` the agent's controls) for this agent's observations ``(..., n_obs)``."""
        obs = np.asarray(observations)
        n_obs = self.observation_space.shape[0]
        if obs.shape[-1:] != (n_obs,) or obs.ndim > 2:
            raise ValueError(f"observation of {self.agent!r} must have shape ({n_obs},) or "
                             f"(N, {n_obs}), got {obs.shape}")
        if self.expert_in_the_loop:
            return np.zeros(obs.shape[:-1] + self.action_space.shape, dtype=np.float32)
        return self.system.agent_expert_actions(obs, self.index, self.base_params, self.control_bound)

    def from_centralised(self, central_obs: np.ndarray) -> np.ndarray:
        """This agent's normalised actions ``(..., 2)`` from centralised observations."""
        if self.expert_in_the_loop:
            return np.zeros(np.shape(central_obs)[:-1] + self.action_space.shape, dtype=np.float32)
        m = self.action_space.shape[0]
        u = self.system.expert_actions(central_obs, self.base_params, self.control_bound)
        return u[..., m * self.index:m * self.index + m]

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3's signature: ``(action, None)``."""
        return self.actions(observation), None
