"""The paper's Liapunov control law as a Stable-Baselines3 policy.

:class:`LiapunovExpert` reads the observation of ``FindPath2Point-v0`` / ``FindPath2Arm-v0`` (single,
vector or SB3 VecEnv), recovers the paper-ordered state and the episode's targets from it
(the env's ``system.expert_actions``; the fixed parameters come from the env), and
returns the control law (3)-(6) / (8)-(11) of :mod:`findpath_env.systems` as the normalised
action ``clip(u / control_bound, -1, 1)``.

**Zero-order hold is not the paper's closed loop.** In plain mode the env holds the action over
a whole RK4 step, so this policy applies the expert's control at the start of the step in all four
RK4 stages; the paper recomputes the control in every stage. That shifts Example 1's arrival by
about 0.2 time units and the arms' by up to 0.03 (docs/corrections.md#per-stage-control), and near
an antitarget, where the control changes fast, it can even fail where the closed loop succeeds.
The observation is float32,
which adds a rounding error of the same kind. The paper's loop itself is the env's
``expert_in_the_loop=True`` mode: there the expert is evaluated inside every RK4 stage by the
env's integrator, the action is a residual on top of it, and this policy returns the zero
residual (reproducing the paper's trajectories bit for bit).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.vec_env import VecEnv

from findpath_env.envs.base import FindPathEnv
from findpath_env.envs.vector import template_env


def findpath_env_of(env: Any) -> FindPathEnv:
    """The single findpath env that describes ``env``: for an SB3 ``VecEnv`` (and its wrappers)
    its sub-env 0, else :func:`findpath_env.envs.vector.template_env` (a single env, the native
    vector env's template, a ``SyncVectorEnv``'s first sub-env); a ``ValueError`` otherwise."""
    if isinstance(env, VecEnv):
        env = env.get_attr("unwrapped", [0])[0]
    return template_env(env)


class LiapunovExpert(BasePolicy):
    """The Liapunov expert of ``env`` as an SB3 policy.

    :param env: a ``FindPath2Point-v0``, ``FindPath2Arm-v0`` or ``FindPathNPoint-v0`` env, single, vectorised (native or
        gymnasium) or an SB3 VecEnv of them; all its sub-envs must share the fixed parameters
        (one scenario or one random distribution), as ``make`` and ``make_vec`` build them.
    """

    def __init__(self, env: Any):
        try:
            inner = findpath_env_of(env)
        except ValueError as exc:
            raise ValueError(f"LiapunovExpert {exc}") from None
        super().__init__(inner.observation_space, inner.action_space)
        self.system_name = inner.system_name
        self.system = inner.system  # its maths on arrays: the law on decoded observations
        self.expert_in_the_loop = bool(inner.expert_in_the_loop)
        self.base_params = np.array(inner.base_params, dtype=np.float64)
        self.control_bound = np.array(inner.control_bound, dtype=np.float64)

    def actions(self, observations: np.ndarray) -> np.ndarray:
        """Normalised expert actions ``(..., n_act)`` float32 for observations ``(..., n_obs)``."""
        obs = np.asarray(observations, dtype=np.float64)
        if self.expert_in_the_loop:
            return np.zeros(obs.shape[:-1] + self.action_space.shape, dtype=np.float32)
        return self.system.expert_actions(obs, self.base_params, self.control_bound)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3's signature: ``(action, None)``; ``observation`` is ``(n_obs,)`` or ``(N, n_obs)``,
        and the action ``(n_act,)`` or ``(N, n_act)`` accordingly."""
        obs = np.asarray(observation)
        n_obs = self.observation_space.shape[0]
        if obs.shape[-1:] != (n_obs,) or obs.ndim > 2:
            raise ValueError(f"observation must have shape ({n_obs},) or (N, {n_obs}), got {obs.shape}")
        return self.actions(obs), None

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return th.as_tensor(self.actions(observation.detach().cpu().numpy()))

    def forward(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self._predict(observation, deterministic)

