"""Saving and loading trained models as single, self-describing ``.zip`` files.

An SB3 model zip plus one extra member, ``findpath.json``: which algorithm, env id, scenario and
env options (residual mode and scale) the model was trained with, and the observation
normalisation statistics if the run used ``VecNormalize``. So ``findpath eval --policy x.zip``
needs nothing else, and copying a model (to ``results/models/``) is copying one file. SB3 ignores
members it does not know, so the file stays loadable by plain ``SAC.load``. An SBX model (the
``sbx`` extra, :mod:`agents.sbx_state`) carries its flax state once more as data, the member
``sbx_state.msgpack``, since SB3's ``save`` keeps it only inside a pickle.

Loading never executes code from the file: the model is rebuilt from its weights and JSON
(:mod:`agents.safe_load`), and a checkpoint's ``VecNormalize`` statistics and replay buffer are
plain ``.npz`` arrays (:func:`save_vecnormalize`, :func:`save_replay_buffer`), not pickles.

Every file is written to a temporary name in its directory and renamed
(:func:`findpath_env.records.atomic_path`).
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from agents import sbx_state
from agents.user_input import UserError
from findpath_env.records import atomic_path

META_NAME = "findpath.json"
#: the SB3 algorithms a model can be (:func:`algo_class`)
ALGO_NAMES = ("ppo", "sac", "td3", "a2c")
#: every algorithm ``findpath train`` runs: SB3's and SBX's (JAX, the ``sbx`` extra)
TRAIN_ALGOS = ALGO_NAMES + sbx_state.SBX_ALGOS


def algo_class(name: str) -> type:
    """The SB3 (or SBX) class of ``name`` (imported here: the CLI parser needs none of it); an
    SBX name without the ``sbx`` extra is a one-line :class:`UserError` saying what to install."""
    if name in sbx_state.SBX_CLASSES:
        return getattr(sbx_state.require_sbx(f"--algo {name}"), sbx_state.SBX_CLASSES[name])
    from stable_baselines3 import A2C, PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3, "a2c": A2C}
    if name not in classes:
        raise UserError(f"unknown algorithm {name!r}; choose from {list(TRAIN_ALGOS)}")
    return classes[name]


def obs_rms_meta(vecnormalize) -> dict[str, Any] | None:
    """The observation-normalisation part of a ``VecNormalize`` (None when not normalising)."""
    if vecnormalize is None or not vecnormalize.norm_obs:
        return None
    rms = vecnormalize.obs_rms
    return {"mean": rms.mean.tolist(), "var": rms.var.tolist(), "count": float(rms.count),
            "clip_obs": float(vecnormalize.clip_obs), "epsilon": float(vecnormalize.epsilon)}


def normalize_obs(obs: np.ndarray, stats: dict[str, Any] | None) -> np.ndarray:
    """``obs`` ``(N, D)`` normalised as ``VecNormalize`` does with ``stats`` (identity if None)."""
    if stats is None:
        return obs
    mean, var = np.asarray(stats["mean"]), np.asarray(stats["var"])
    out = (obs - mean) / np.sqrt(var + stats["epsilon"])
    return np.clip(out, -stats["clip_obs"], stats["clip_obs"]).astype(np.float32)


def save_model(model, path: str | os.PathLike, meta: dict[str, Any], vecnormalize=None) -> None:
    """Write ``model`` to ``path`` (a ``.zip``) with ``meta`` and the normalisation stats (and,
    for an SBX model, its state as data: :data:`agents.sbx_state.STATE_MEMBER`)."""
    meta = {**meta, "obs_normalization": obs_rms_meta(vecnormalize),
            "num_timesteps": int(model.num_timesteps)}
    with atomic_path(path, ".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
            zf.writestr(META_NAME, json.dumps(meta, indent=1))
            if sbx_state.is_sbx(model):
                zf.writestr(sbx_state.STATE_MEMBER, sbx_state.state_bytes(model))


#: ``findpath.json``'s ``algo`` of a lone SB3 policy (behaviour cloning, DAgger: no algorithm)
POLICY_ALGO = "policy"
POLICY_MEMBER = "policy.pth"


def save_policy(policy, path: str | os.PathLike, meta: dict[str, Any], vecnormalize=None) -> None:
    """Write an SB3 ``BasePolicy`` (``policy.save()``'s format, as member ``policy.pth``) and
    ``meta`` (``algo`` = :data:`POLICY_ALGO`) to the ``.zip`` ``path``: what ``findpath eval``
    loads like any model, weights-only (:func:`agents.safe_load.load_policy_file`)."""
    meta = {**meta, "algo": POLICY_ALGO, "obs_normalization": obs_rms_meta(vecnormalize)}
    buffer = io.BytesIO()
    policy.save(buffer)
    with atomic_path(path, ".zip") as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            zf.writestr(POLICY_MEMBER, buffer.getvalue())
            zf.writestr(META_NAME, json.dumps(meta, indent=1))


def read_meta(path: str | os.PathLike) -> dict[str, Any]:
    """The ``findpath.json`` of a model zip, or a :class:`UserError` saying what is wrong."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"model file {str(p)!r} does not exist")
    try:
        with zipfile.ZipFile(p) as zf:
            if META_NAME not in zf.namelist():
                raise UserError(f"{str(p)!r} is not a findpath model (no {META_NAME}; "
                                "save models with 'findpath train')")
            meta = json.loads(zf.read(META_NAME))
    except (zipfile.BadZipFile, json.JSONDecodeError, OSError) as exc:
        raise UserError(f"model file {str(p)!r} cannot be read: {exc}") from None
    for key in ("algo", "env"):
        if key not in meta:
            raise UserError(f"model file {str(p)!r}: {META_NAME} lacks {key!r}")
    return meta


def env_spaces(env_id: str, env_options: dict[str, Any] | None = None):
    """``(observation_space, action_space)`` of one ``env_id`` env with ``env_options``."""
    import gymnasium as gym

    from agents.envs import check_env_id

    check_env_id(env_id)
    env = gym.make(env_id, **(env_options or {}))
    try:
        return env.observation_space, env.action_space
    finally:
        env.close()


def load_model(path: str | os.PathLike, device: str = "cpu", env=None,
               settings: dict[str, Any] | None = None, trust_pickle: bool = False,
               spaces: tuple[Any, Any] | None = None, **load_kwargs):
    """``(model, meta)`` of a model zip written by :func:`save_model`, built from its weights and
    JSON only (:func:`agents.safe_load.load_sb3_zip`: nothing in the file is un-pickled unless
    ``trust_pickle``). The spaces are ``env``'s, else ``spaces``, else those of the model's env;
    ``settings`` replaces training settings the JSON cannot carry (a resumed run's own)."""
    from agents.safe_load import load_sb3_zip

    meta = read_meta(path)
    if env is not None:
        spaces = (env.observation_space, env.action_space)
    elif spaces is None:
        spaces = env_spaces(meta["env"], meta.get("env_options"))
    model = load_sb3_zip(path, algo_class(meta["algo"]), *spaces, device=device, env=env,
                         settings=settings, trust_pickle=trust_pickle, **load_kwargs)
    return model, meta


# ---------------------------------------------------------------------- checkpoint state as arrays
VECNORM_SETTINGS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")


def save_vecnormalize(vecnormalize, path: str | os.PathLike) -> None:
    """``VecNormalize`` statistics and settings as a plain ``.npz`` (no pickle); a statistic it
    does not keep (``obs_rms`` with ``norm_obs=False``) is left out."""
    arrays = {f"{name}_{field}": np.asarray(getattr(getattr(vecnormalize, name), field))
              for name in ("obs_rms", "ret_rms") if hasattr(vecnormalize, name)
              for field in ("mean", "var", "count")}
    arrays["returns"] = np.asarray(vecnormalize.returns)
    for key in VECNORM_SETTINGS:
        arrays[key] = np.asarray(getattr(vecnormalize, key))
    with atomic_path(path, ".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def load_vecnormalize(path: str | os.PathLike, venv):
    """A training ``VecNormalize`` over ``venv`` with the statistics of :func:`save_vecnormalize`."""
    from stable_baselines3.common.vec_env import VecNormalize

    with np.load(path, allow_pickle=False) as data:
        settings = {k: data[k].item() for k in VECNORM_SETTINGS}
        vecnormalize = VecNormalize(venv, training=True, **settings)
        for name in ("obs_rms", "ret_rms"):
            if f"{name}_mean" not in data:  # not kept (norm_obs=False)
                continue
            rms = getattr(vecnormalize, name)
            rms.mean, rms.var = data[f"{name}_mean"].copy(), data[f"{name}_var"].copy()
            rms.count = data[f"{name}_count"].item()
        vecnormalize.returns = data["returns"].copy()
    return vecnormalize


REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def save_replay_buffer(buffer, path: str | os.PathLike) -> None:
    """An SB3 ``ReplayBuffer``'s arrays, ``pos`` and ``full`` as a plain ``.npz`` (no pickle)."""
    arrays = {k: getattr(buffer, k) for k in REPLAY_ARRAYS if getattr(buffer, k, None) is not None}
    with atomic_path(path, ".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays, pos=np.asarray(buffer.pos), full=np.asarray(buffer.full))


def load_replay_buffer(buffer, path: str | os.PathLike) -> None:
    """Fill ``buffer`` (the model's own, same size) from :func:`save_replay_buffer`'s file."""
    with np.load(path, allow_pickle=False) as data:
        for key in REPLAY_ARRAYS:
            if key in data:
                if data[key].shape != getattr(buffer, key).shape:
                    raise UserError(f"replay buffer {str(path)!r}: {key} has shape "
                                    f"{data[key].shape}, the model's buffer {getattr(buffer, key).shape}")
                setattr(buffer, key, data[key].copy())
        buffer.pos, buffer.full = int(data["pos"]), bool(data["full"])


def check_spaces(model, observation_space, action_space, where: str) -> None:
    """A :class:`UserError` if the model's spaces differ from the env's."""
    if model.observation_space.shape != observation_space.shape:
        raise UserError(f"{where}: model observations have shape {model.observation_space.shape}, "
                        f"the env's {observation_space.shape}")
    if model.action_space.shape != action_space.shape:
        raise UserError(f"{where}: model actions have shape {model.action_space.shape}, "
                        f"the env's {action_space.shape}")
