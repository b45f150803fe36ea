"""Hyperparameter files, rl-baselines3-zoo style: finding an algorithm's block for an env id,
applying the residual block and ``--hyperparams`` overrides, checking the values' ranges.

Hyperparameters come from ``configs/hyperparams/<algo>.yml`` (or ``--conf-file``), keyed by env
id, with zoo keys (``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` as a
string, ``noise_type``/``noise_std``, ``lin_<x>`` learning-rate schedules, ``env_kwargs``): the
same file runs unchanged under ``python -m rl_zoo3.train --conf-file``. findpath's own keys
(``residual_scale``, ``critic_warmup``) live under the top-level key ``residual:``, keyed by env
id again, and override the env's block under ``--residual`` (zoo reads only the block of its
``--env``, so it never sees them); ``--hyperparams k=v`` overrides last. The SBX algorithms
(``sbx-sac``, ``sbx-td3``, ``sbx-ppo``) read the SB3 file of the same algorithm unless
``configs/hyperparams/sbx-<algo>.yml`` exists (``sbx-crossq`` has its own).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.sbx_state import SBX_ALGOS, SBX_PREFIX
from agents.user_input import UserError, parse_key_values
from findpath_env.scenario import config_dir, load_yaml


#: learning from the expert (agents/imitation.py); their models are PPO zips
IMITATION_ALGOS = ("bc", "dagger", "bc-ppo")
#: keys of a hyperparameter block that are not arguments of the algorithm's constructor
SPECIAL_KEYS = ("n_timesteps", "n_envs", "normalize", "noise_type", "noise_std", "env_kwargs",
                "deploy_env_kwargs", "train_env_kwargs", "residual_scale", "critic_warmup",
                "shared_policy", "init_policy")
#: top-level key of a hyperparameter file: ``{env id: overrides}`` under ``--residual``. Not an
#: env id, so rl-baselines3-zoo (which reads only the block of its ``--env``) never sees it
RESIDUAL_KEY = "residual"
DEFAULT_RESIDUAL_SCALE = 0.3


def hyperparams_path(algo: str) -> Path:
    """The packaged hyperparameter file of ``algo``: ``configs/hyperparams/<algo>.yml``. An SBX
    algorithm without a file of its own reads its SB3 twin's (``sbx-sac`` -> ``sac.yml``), so the
    two learners compare on the same settings and networks."""
    folder = config_dir() / "hyperparams"
    own = folder / f"{algo}.yml"
    if algo in SBX_ALGOS and not own.is_file():
        return folder / f"{algo.removeprefix(SBX_PREFIX)}.yml"
    return own


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``--hyperparams k=v ...`` as a dict, each value parsed as YAML (``1e-3``, ``true``, ``[64, 64]``)."""
    return parse_key_values(items, "--hyperparams")


def resolve_config(algo: str, env_id: str, residual: bool, conf_file: str | None,
                   overrides: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameter block for ``algo`` on ``env_id`` (residual block and overrides applied)."""
    path = Path(conf_file) if conf_file else hyperparams_path(algo)
    table = load_yaml(path, "hyperparameter file") or {}
    if not isinstance(table, dict):
        raise UserError(f"hyperparameter file {str(path)!r} must map env ids to settings")
    if env_id not in table:
        raise UserError(f"hyperparameter file {str(path)!r} has no entry for {env_id!r} "
                        f"(has {sorted(table)})")
    block = dict(table[env_id])
    if "residual" in block:
        raise UserError(f"hyperparameter file {str(path)!r}: the residual overrides of {env_id} "
                        f"belong under the top-level key 'residual:' (residual: {{{env_id}: ...}}), "
                        "not inside the env's block, which rl-baselines3-zoo passes to the algorithm")
    if residual:
        extra = table.get(RESIDUAL_KEY) or {}
        if not isinstance(extra, dict) or not isinstance(extra.get(env_id) or {}, dict):
            raise UserError(f"hyperparameter file {str(path)!r}: '{RESIDUAL_KEY}:' must map env "
                            "ids to settings")
        block.update(extra.get(env_id) or {})
    block.update(overrides)
    return block


#: ranges of common hyperparameters, checked before SB3 sees them (it would fail late or NaN)
RANGES: dict[str, tuple[float, float]] = {
    "gamma": (0.0, 1.0), "gae_lambda": (0.0, 1.0), "tau": (0.0, 1.0), "clip_range": (0.0, 10.0),
    "ent_coef": (0.0, 10.0), "vf_coef": (0.0, 100.0), "max_grad_norm": (0.0, 1e9),
    "noise_std": (0.0, 10.0), "residual_scale": (0.0, 10.0),
}
POSITIVE_INTS = ("n_steps", "batch_size", "n_epochs", "buffer_size", "gradient_steps",
                 "policy_delay", "n_envs", "n_timesteps")


def check_values(block: dict[str, Any]) -> None:
    """A :class:`UserError` naming the first out-of-range value of ``block``."""
    for key in ("env_kwargs", "deploy_env_kwargs", "train_env_kwargs"):
        value = block.get(key)
        if value is not None and not isinstance(value, dict):
            raise UserError(f"hyperparameter {key} must be a mapping of env options (e.g. "
                            f"{{num_objects: 3}}), got {value!r}")
    for key, (lo, hi) in RANGES.items():
        v = block.get(key)
        if v is None or (key == "ent_coef" and isinstance(v, str)):
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise UserError(f"hyperparameter {key} must be a number in [{lo:g}, {hi:g}], got {v!r}")
    for key in POSITIVE_INTS:
        v = block.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < (1 if key != "gradient_steps" else -1) or v == 0):
            raise UserError(f"hyperparameter {key} must be a positive integer, got {v!r}")
    lr = block.get("learning_rate")
    if lr is not None and not (isinstance(lr, str) and lr.startswith("lin_")) and (
            isinstance(lr, bool) or not isinstance(lr, (int, float)) or not lr > 0):
        raise UserError(f"hyperparameter learning_rate must be a positive number or lin_<x>, "
                        f"got {lr!r}")
