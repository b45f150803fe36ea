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
from agents.user_input import UserError
from agents.vec_adapter import GymnasiumVecEnv, make_vector


def env_options(config: RunConfig, deployed: bool = False) -> dict[str, Any]:
    """Keyword arguments of ``gymnasium.make_vec`` for a resolved config: ``env_kwargs``, the
    scenario and the residual mode. The env's shaping is an undiscounted potential difference by
    default, whatever the agent's ``gamma`` (:mod:`findpath_env.envs.task`, "Why it cannot be
    gamed"), so nothing of the agent's discount is passed to the env.

    ``deployed``: the options of the env the model is selected and used in (the EvalCallback's
    env, the model file's env options), ``deploy_env_kwargs`` over ``env_kwargs``. A residual
    trained on the hard tier from the start and deployed behind ``residual_gate: stalled`` is
    the use (``configs/hyperparams/ppo_steered_gated.yml``). The training envs' options are
    ``train_env_kwargs`` over everything else, the run's scenario included: a start distribution
    to learn from (``configs/hyperparams/ppo_fast.yml`` trains PPO on
    ``random-plus-anywhere`` and selects and scores it on the run's tier)."""
    kwargs = dict(config.hyperparams.get("env_kwargs") or {})
    if deployed:
        kwargs.update(config.hyperparams.get("deploy_env_kwargs") or {})
    if config.scenario:
        kwargs["scenario"] = config.scenario
    if not deployed:
        kwargs.update(config.hyperparams.get("train_env_kwargs") or {})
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


def shared_objects(config: RunConfig) -> list[int] | None:
    """The numbers of objects a shared-policy run trains on (its block's ``shared_policy``:
    ``{objects: [3, 4]}``, or ``true`` for the block's ``num_objects``); None for any other run.
    A :class:`UserError` for a block it cannot train (:mod:`agents.shared_policy`)."""
    value = config.hyperparams.get("shared_policy")
    if not value:
        return None
    where = "shared_policy"
    if config.env != "FindPathNPoint-v0" or not config.residual:
        raise UserError(f"{where} trains a residual on FindPathNPoint-v0's expert: use --env "
                        f"FindPathNPoint-v0 --residual, got {config.env}"
                        f"{'' if config.residual else ' without --residual'}")
    norm = normalize_kwargs(config.hyperparams.get("normalize")) or {}
    if norm.get("norm_obs", True) and config.hyperparams.get("normalize"):
        raise UserError(f"{where}: its agent rows are scaled by fixed constants (their mask must "
                        "stay 0/1): set normalize to dict(norm_obs=False, ...)")
    objects = value.get("objects") if isinstance(value, dict) else None
    if objects is None:
        objects = [int((config.hyperparams.get("env_kwargs") or {}).get("num_objects", 4))]
    if not isinstance(objects, list) or not objects or \
            not all(isinstance(n, int) and not isinstance(n, bool) and 2 <= n <= 8 for n in objects):
        raise UserError(f"{where}.objects must be a list of object counts in 2..8, got {objects!r}")
    return objects


def make_sb3_env(config: RunConfig, n_envs: int, seed: int, training: bool = True):
    """SB3 VecEnv over the native vector env: monitored (SB3 logs ``is_success``) and, if configured,
    ``VecNormalize`` (not updated and reward not normalised when ``training`` is False; then
    the env is the deployed one, :func:`env_options`). A
    shared-policy run's (:func:`shared_objects`) has one row per object: ``n_envs`` scenes of
    each number of objects (:class:`agents.shared_policy.AgentRowsVectorEnv`)."""
    objects = shared_objects(config)
    options = env_options(config, deployed=not training)
    if objects is None:
        inner = make_vector(config.env, n_envs, **options)
    else:
        from agents.shared_policy import AgentRowsVectorEnv

        inner = AgentRowsVectorEnv([make_vector(config.env, n_envs, **{**options, "num_objects": n})
                                    for n in objects])
    venv = VecMonitor(GymnasiumVecEnv(inner))
    venv.seed(seed)
    norm = normalize_kwargs(config.hyperparams.get("normalize"))
    if norm is not None:
        if not training:
            norm = {**norm, "norm_reward": False}
        venv = VecNormalize(venv, training=training, **norm)
    return venv
