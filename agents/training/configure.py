"""A run's configuration: built from ``findpath train``'s arguments (a :class:`RunConfig`),
written to its folder as ``config.yml`` and read back (what ``--resume`` reads).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

import yaml

from agents.envs import check_env_id, check_scenario
from agents.model_io import algo_class
from agents.run_config import RunConfig
from agents.sbx_state import SBX_ALGOS
from agents.training.hyperparams import check_values, parse_overrides, resolve_config
from agents.training.warm_start import init_policy_path
from agents.user_input import UserError, at_least, parse_key_values
from findpath_env.records import atomic_path
from findpath_env.scenario import load_yaml


def build_config(args: argparse.Namespace, overrides: dict[str, Any] | None = None) -> RunConfig:
    """The resolved configuration of a fresh run from the command line (``overrides``: the
    hyperparameter overrides, default parsed from ``args.hyperparams``)."""
    algo_class(args.algo)
    if args.residual and args.algo in SBX_ALGOS:
        raise UserError(f"--residual learns on SB3's torch policies (zero-initialised actor, "
                        f"critic warm-up), not with --algo {args.algo}")
    check_env_id(args.env)
    block = resolve_config(args.algo, args.env, args.residual, args.conf_file,
                           parse_overrides(args.hyperparams) if overrides is None else overrides)
    raw_env = getattr(args, "env_kwargs", None)  # K=V strings (the command line) or a mapping
    cli_env = dict(raw_env) if isinstance(raw_env, dict) else parse_key_values(raw_env, "--env-kwargs")
    if cli_env:  # --env-kwargs over the hyperparameter block's env_kwargs
        block = {**block, "env_kwargs": {**(block.get("env_kwargs") or {}), **cli_env}}
    check_values(block)
    if block.get("init_policy") is not None:
        if args.algo in SBX_ALGOS:
            raise UserError(f"hyperparameter init_policy starts SB3's torch policies, not "
                            f"--algo {args.algo}")
        init_policy_path(block["init_policy"], int(args.seed))
    check_scenario(args.env, args.scenario, block.get("env_kwargs"))
    for flag, value in (("--eval-freq", args.eval_freq), ("--eval-episodes", args.eval_episodes)):
        at_least(value, 1, flag)
    if args.save_freq is not None:
        at_least(args.save_freq, 1, "--save-freq")
    n_envs = int(args.n_envs or block.get("n_envs", 1))
    n_timesteps = int(args.timesteps or block.get("n_timesteps", 0))
    if n_envs < 1 or n_timesteps < 1:
        raise UserError(f"n_envs and n_timesteps must be >= 1, got {n_envs} and {n_timesteps}")
    return RunConfig(
        algo=args.algo, env=args.env, scenario=args.scenario, seed=int(args.seed),
        residual=bool(args.residual), n_envs=n_envs, n_timesteps=n_timesteps,
        eval_freq=int(args.eval_freq), eval_episodes=int(args.eval_episodes),
        save_freq=int(args.save_freq or max(args.eval_freq, 10_000)), device=args.device,
        hyperparams=block,
        command="findpath train " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        if sys.argv[1:2] == ["train"] else "findpath train (API)")


def write_config(config: RunConfig, out: Path) -> None:
    """``out/config.yml``, atomically: :meth:`RunConfig.to_dict` as YAML."""
    with atomic_path(out / "config.yml") as tmp:
        tmp.write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))


def read_config(out: Path) -> RunConfig:
    """The :class:`RunConfig` of the run folder ``out`` (which must hold a checkpoint): its
    ``config.yml``, as this version or an earlier one wrote it."""
    if not (out / "config.yml").is_file() or not (out / "checkpoint.json").is_file():
        raise UserError(f"cannot resume: {str(out)!r} has no config.yml and checkpoint.json "
                        "(no checkpoint was written yet)")
    path = out / "config.yml"
    return RunConfig.from_dict(load_yaml(path, "run configuration"), source=str(path))
