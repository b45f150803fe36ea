"""A run that starts from another model's policy: bc-ppo's start (PPO at a BC model's policy
weights and observation statistics, the statistics then frozen: :mod:`agents.imitation`), and the
``init_policy`` hyperparameter key (a curriculum: continue a trained policy on other tasks).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch as th
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize

from agents.model_io import load_model
from agents.user_input import UserError


def warm_start(model, env, source: Mapping[str, Any]) -> None:
    """Start PPO ``model`` (and its ``VecNormalize`` ``env``) at the BC model ``source["model"]``:
    its policy weights and observation statistics, and ``log_std`` set to ``source["log_std"]``
    unless that is None (bc-ppo, :mod:`agents.imitation`)."""
    # read with the new model's spaces (a shared policy's are its agent rows, not the env's)
    bc, meta = load_model(source["model"], device=model.device,
                          spaces=(model.observation_space, model.action_space))
    try:
        model.policy.load_state_dict(bc.policy.state_dict())
    except RuntimeError as exc:
        raise UserError(f"model {source['model']!r} does not fit the {type(model).__name__} "
                        f"policy: {exc}".splitlines()[0]) from None
    stats = meta.get("obs_normalization")
    if isinstance(env, VecNormalize) and stats is not None:
        env.obs_rms.mean = np.asarray(stats["mean"], dtype=np.float64)
        env.obs_rms.var = np.asarray(stats["var"], dtype=np.float64)
        env.obs_rms.count = float(stats["count"])
    if source.get("log_std") is not None:
        with th.no_grad():
            model.policy.log_std.fill_(float(source["log_std"]))


def freeze_observation_statistics(env) -> None:
    """Stop ``VecNormalize`` ``env`` updating its observation statistics (its reward statistics
    still update). bc-ppo keeps BC's: the policy was fitted on observations normalised by them,
    and letting PPO's rollouts move them shifts every input of the warm-started policy. Measured
    on the arms: with updating statistics the BC policy's 35 % fell to 0 % within 16k steps while
    its weights were still BC's (critic warm-up); frozen, it stayed at 55-75 %."""
    class FrozenRunningMeanStd(RunningMeanStd):
        def update(self, arr: np.ndarray) -> None:  # frozen: the statistics stay as they are
            return None

    frozen = FrozenRunningMeanStd(shape=env.obs_rms.mean.shape)
    frozen.mean, frozen.var, frozen.count = env.obs_rms.mean, env.obs_rms.var, env.obs_rms.count
    env.obs_rms = frozen


def init_policy_path(value: Any, seed: int) -> Path:
    """The model file the ``init_policy`` hyperparameter names for the run of ``seed``
    (``{seed}`` in it becomes the seed, so each seed of a benchmark continues its own seed's
    model), or a :class:`UserError` naming the key."""
    if not isinstance(value, str) or not value.endswith(".zip"):
        raise UserError(f"hyperparameter init_policy must be the path of a model .zip written by "
                        f"findpath train ('{{seed}}' for the run's seed), got {value!r}")
    try:
        path = Path(value.format(seed=seed))
    except (KeyError, IndexError, ValueError):
        raise UserError(f"hyperparameter init_policy: {value!r} may only contain the "
                        f"placeholder {{seed}}") from None
    if not path.is_file():
        raise UserError(f"hyperparameter init_policy: no model file at {str(path)!r}")
    return path
