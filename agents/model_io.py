"""Saving and loading trained models as single, self-describing ``.zip`` files.

An SB3 model zip plus one extra member, ``findpath.json``: which algorithm, env id, scenario and
env options (residual mode and scale) the model was trained with, and the observation
normalisation statistics if the run used ``VecNormalize``. So ``findpath eval --policy x.zip``
needs nothing else, and copying a model (to ``results/models/``) is copying one file. SB3 ignores
members it does not know, so the file stays loadable by plain ``SAC.load``.

Every file is written to a temporary name in its directory and renamed (:func:`atomic_path`).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from agents.cli import UserError

META_NAME = "findpath.json"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 is for the temporary only
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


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
    """Write ``model`` to ``path`` (a ``.zip``) with ``meta`` and the normalisation stats."""
    meta = {**meta, "obs_normalization": obs_rms_meta(vecnormalize),
            "num_timesteps": int(model.num_timesteps)}
    with atomic_path(path, ".zip") as tmp:
        model.save(tmp)
        with zipfile.ZipFile(tmp, "a") as zf:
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


def load_model(path: str | os.PathLike, device: str = "cpu", env=None):
    """``(model, meta)`` of a model zip written by :func:`save_model`."""
    from agents.train import algo_class

    meta = read_meta(path)
    try:
        model = algo_class(meta["algo"]).load(str(path), device=device, env=env)
    except (ValueError, KeyError, RuntimeError, zipfile.BadZipFile) as exc:
        raise UserError(f"model file {str(path)!r} cannot be loaded: {exc}".splitlines()[0]) from None
    return model, meta


def check_spaces(model, observation_space, action_space, where: str) -> None:
    """A :class:`UserError` if the model's spaces differ from the env's."""
    if model.observation_space.shape != observation_space.shape:
        raise UserError(f"{where}: model observations have shape {model.observation_space.shape}, "
                        f"the env's {observation_space.shape}")
    if model.action_space.shape != action_space.shape:
        raise UserError(f"{where}: model actions have shape {model.action_space.shape}, "
                        f"the env's {action_space.shape}")
