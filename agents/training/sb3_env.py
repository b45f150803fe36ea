"""The SB3 side of a run's envs: the env options a resolved config gives ``gymnasium.make_vec``,
and the monitored, optionally ``VecNormalize``-d SB3 ``VecEnv`` over the native vector env
(:class:`agents.vec_adapter.GymnasiumVecEnv`).
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.envs import residual_env_kwargs
from agents.run_config import RunConfig
from agents.training.hyperparams import DEFAULT_RESIDUAL_SCALE
from agents.training.sb3_kwargs import parse_policy_kwargs
from agents.vec_adapter import GymnasiumVecEnv, make_vector


def env_options(config: RunConfig) -> dict[str, Any]:
    """Keyword arguments of ``gymnasium.make_vec`` for a resolved config: ``env_kwargs``, the
    scenario and the residual mode. The env's shaping is an undiscounted potential difference by
    default, whatever the agent's ``gamma`` (:mod:`findpath_env.envs.task`, "Why it cannot be
    gamed"), so nothing of the agent's discount is passed to the env."""
    kwargs = dict(config.hyperparams.get("env_kwargs") or {})
    if config.scenario:
        kwargs["scenario"] = config.scenario
    if config.residual:
        kwargs.update(residual_env_kwargs(
            config.hyperparams.get("residual_scale", DEFAULT_RESIDUAL_SCALE)))
    return kwargs


def normalize_kwargs(value) -> dict[str, Any] | None:
    if not value:
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        return parse_policy_kwargs(value, "normalize")
    return dict(value)


def make_sb3_env(config: RunConfig, n_envs: int, seed: int, training: bool = True):
    """SB3 VecEnv over the native vector env: monitored (SB3 logs ``is_success``) and, if configured,
    ``VecNormalize`` (not updated and reward not normalised when ``training`` is False)."""
    venv = VecMonitor(GymnasiumVecEnv(make_vector(config.env, n_envs, **env_options(config))))
    venv.seed(seed)
    norm = normalize_kwargs(config.hyperparams.get("normalize"))
    if norm is not None:
        if not training:
            norm = {**norm, "norm_reward": False}
        venv = VecNormalize(venv, training=training, **norm)
    return venv
