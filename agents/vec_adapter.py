"""A Gymnasium :class:`~gymnasium.vector.VectorEnv` seen as an SB3
:class:`~stable_baselines3.common.vec_env.VecEnv`, so SB3 trains on the findpath envs' native
batched vector env (one NumPy call for all sub-envs) instead of N Python envs.

Conventions bridged:

* SB3 resets a finished sub-env within the same ``step`` and puts the last observation of the
  episode in ``infos[i]["terminal_observation"]``. Gymnasium vector envs in ``SameStep`` mode do
  the same (``info["final_obs"]``); in ``NextStep`` / ``Disabled`` mode the adapter resets the
  finished rows at once with ``reset(options={"reset_mask": done})``.
* Gymnasium's dict-of-arrays ``info`` (with ``_key`` masks) becomes SB3's list of per-env dicts.
  SB3 reads infos only at episode ends (``is_success``, ``episode``), so only the rows that
  finished get their info; ``TimeLimit.truncated`` is set for truncations.
* ``seed(s)`` (called by SB3's ``set_random_seed``) seeds the next ``reset`` with ``s, s+1, ...``.
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

# re-exported: they lived here; agents.envs holds them now, so commands that need no SB3 (the
# expert's evaluation, expert-map) do not import torch
from agents.envs import check_env_id, check_scenario, make_vector  # noqa: F401
from findpath_env.envs.vector import FindPathVectorEnv


def split_info(info: dict[str, Any], n: int, rows: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Gymnasium's vector ``info`` (arrays with ``_key`` masks, nested dicts) as ``n`` dicts;
    only the rows ``rows`` (bool ``(n,)``, default all) are filled, the others stay empty."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    which = range(n) if rows is None else np.flatnonzero(rows)
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}", None)
        parts = split_info(value, n, rows) if isinstance(value, dict) else value
        for i in which:
            if mask is None or mask[i]:
                out[i][key] = parts[i]
    return out


class GymnasiumVecEnv(VecEnv):
    """SB3 ``VecEnv`` over a Gymnasium vector env (see the module docstring)."""

    def __init__(self, env: gym.vector.VectorEnv):
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.mode = AutoresetMode(env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP))
        self._actions: np.ndarray | None = None
        self.render_mode = getattr(env, "render_mode", None)

    # ------------------------------------------------------------------ VecEnv API
    def reset(self):
        seeds: Any = self._seeds if any(s is not None for s in self._seeds) else None
        if seeds is not None and seeds == list(range(seeds[0], seeds[0] + self.num_envs)):
            seeds = seeds[0]  # what SB3's seed() sets; an int is what every vector env takes
        options = self._options[0] if self._options and self._options[0] else None
        obs, info = self.env.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = split_info(info, self.num_envs)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, term, trunc, info = self.env.step(self._actions)
        reward = np.asarray(reward)
        term, trunc = np.asarray(term, dtype=bool), np.asarray(trunc, dtype=bool)
        done = term | trunc
        if not done.any():  # the common step: nothing to report
            return obs, reward.astype(np.float32, copy=False), done, [{} for _ in range(self.num_envs)]
        infos = split_info(info, self.num_envs, done)
        if self.mode is AutoresetMode.SAME_STEP:
            final = split_info(info["final_info"], self.num_envs, done) \
                if "final_info" in info else [{} for _ in range(self.num_envs)]
            for i in np.flatnonzero(done):
                infos[i] = {**final[i], "terminal_observation": info["final_obs"][i]}
        else:
            terminal = obs[done].copy()
            obs = np.array(obs, copy=True)
            obs[done] = self._reset_rows(done)[done]
            for i, t in zip(np.flatnonzero(done), terminal):
                infos[i]["terminal_observation"] = t
        for i in np.flatnonzero(trunc & ~term):
            infos[i]["TimeLimit.truncated"] = True
        return obs, reward.astype(np.float32, copy=False), done, infos

    def _reset_rows(self, done: np.ndarray) -> np.ndarray:
        """Reset the rows ``done`` now (Gymnasium's ``reset(options={"reset_mask": done})``);
        the observations ``(N, D)`` (only ``done`` rows new)."""
        obs, info = self.env.reset(options={"reset_mask": done})
        for i, d in enumerate(split_info(info, self.num_envs)):
            if done[i]:
                self.reset_infos[i] = d
        return obs

    def close(self) -> None:
        self.env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frame = self.env.render()
        return [frame] if frame is not None else [None]

    # ------------------------------------------------------------------ attributes
    def _target(self, i: int) -> Any:
        """What sub-env ``i``'s attributes are read from: a Gymnasium ``SyncVectorEnv``'s Python
        sub-env, else the native vector env's single-env ``template`` (findpath), else the env."""
        u = self.env.unwrapped
        if isinstance(u, SyncVectorEnv):
            return u.envs[i]
        if isinstance(u, FindPathVectorEnv):
            return u.template
        return u

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self._target(i), attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self._target(i), attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None,
                   **method_kwargs) -> list[Any]:
        return [getattr(self._target(i), method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
