"""``findpath tune``: search an algorithm's hyperparameters with Optuna, on Ray Tune or without.

    findpath tune --algo ppo --env FindPath2Point-v0 --trials 50 --budget 200000
    findpath tune --algo sac --env FindPath2Arm-v0 --trials 20 --budget 50000 --no-ray
    findpath train --algo ppo --env FindPath2Point-v0 --conf-file runs/tune/ppo_FindPath2Point-v0_random/ppo.yml

* **Search space**: rl-baselines3-zoo's samplers (``rl_zoo3.hyperparams_opt``, the zoo's
  ``--optimize`` space) on top of the env's block of ``configs/hyperparams/<algo>.yml`` (or
  ``--conf-file``); ``--hyperparams k=v`` fixes keys over both (fixed, not searched).
* **A trial** trains ``--budget`` env steps (``findpath train``'s
  :func:`agents.training.loop.train`, one CPU and one thread) with ``--seed`` on the tier (the env's ``scenario``) and evaluates
  ``--n-evaluations`` times with the EvalCallback (``--eval-episodes`` episodes on its own seeds,
  never the benchmark's held-out ones). Each evaluation's success rate is the intermediate
  result the pruner sees; the objective is the last one's. On-policy algorithms collect whole
  rollouts, so a trial can overrun ``--budget`` by up to one rollout (``n_steps * n_envs``).
* **Search**: Optuna's TPE sampler, seeded by ``--seed``, and successive halving (reduction
  factor :data:`agents.sweeps.tuning.trial.REDUCTION_FACTOR`, first rung at the first evaluation): with Ray through
  ``ray.tune.search.optuna.OptunaSearch`` and Tune's ``ASHAScheduler`` (local Ray or
  ``--address``, :mod:`agents.sweeps.ray_session`); with ``--no-ray`` through Optuna's own study in
  ``<out>/optuna.db`` and its ``SuccessiveHalvingPruner``. Either resumes when rerun.
* **Output** in ``--out``: ``<algo>.yml``, the best complete trial's block (most successes, then
  highest mean reward) in the zoo's layout (``{env id: {key: value}}``, plain zoo keys,
  ``policy_kwargs`` as a string), which ``findpath train --conf-file`` reads; ``trials.json``,
  every trial's parameters, state and results. A table of the trials is shown as it runs.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from agents.envs import check_env_id, check_scenario, make_vector
from agents.model_io import ALGO_NAMES, algo_class
from agents.sweeps.benchmark.runs import resolve_tier, tier_slug
from agents.sweeps.ray_session import (
    add_address_argument, ray_session, require_sweep, restorable_experiment,
)
from agents.sweeps.sweep_dir import claim_sweep_dir
from agents.sweeps.tuning.optuna_search import tune_with_optuna
from agents.sweeps.tuning.ray_search import tune_with_ray
from agents.sweeps.tuning.results import best_record, write_outputs
from agents.sweeps.tuning.space import sample
from agents.sweeps.tuning.trial import METRIC
from agents.training.hyperparams import check_values, parse_overrides, resolve_config
from agents.user_input import UserError, at_least, output_dir, parse_key_values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algo", required=True, help=f"one of {', '.join(ALGO_NAMES)}")
    parser.add_argument("--env", required=True, help="env id")
    parser.add_argument("--tier", default="random", help="the env's scenario (default random)")
    parser.add_argument("--trials", type=int, required=True, help="number of trials")
    parser.add_argument("--budget", type=int, required=True, help="env steps per trial")
    parser.add_argument("--n-evaluations", type=int, default=4,
                        help="EvalCallback evaluations per trial (intermediate results)")
    parser.add_argument("--eval-episodes", type=int, default=8, help="episodes per evaluation")
    parser.add_argument("--seed", type=int, default=0, help="training seed of every trial and TPE's seed")
    parser.add_argument("--hyperparams", nargs="+", metavar="K=V", help="fixed hyperparameters (not searched)")
    parser.add_argument("--env-kwargs", nargs="+", metavar="K=V", default=None,
                        help="env options, values read as YAML (FindPathNPoint-v0: num_objects=4 "
                             "dim=3); every trial's block and the best <algo>.yml record them")
    parser.add_argument("--conf-file", default=None,
                        help="base hyperparameter YAML (default configs/hyperparams/<algo>.yml)")
    parser.add_argument("--jobs", type=int, default=None, help="at most this many trials at once (Ray)")
    add_address_argument(parser)
    parser.add_argument("--no-ray", action="store_true",
                        help="run the trials one after another in this process (Optuna's own study)")
    parser.add_argument("--out", default=None,
                        help="sweep directory (default runs/tune/<algo>_<env>_<tier>)")


def build_settings(args: argparse.Namespace) -> dict[str, Any]:
    """Every flag checked, before anything is started or written; what each trial needs."""
    for flag, value in (("--trials", args.trials), ("--budget", args.budget),
                        ("--n-evaluations", args.n_evaluations),
                        ("--eval-episodes", args.eval_episodes)):
        at_least(value, 1, flag)
    if args.jobs is not None:
        at_least(args.jobs, 1, "--jobs")
    if args.budget < args.n_evaluations:
        raise UserError(f"--budget must be >= --n-evaluations ({args.n_evaluations}), "
                        f"got {args.budget}")
    if args.no_ray and (args.address or args.jobs):
        raise UserError("--no-ray runs in this process: drop --address and --jobs")
    algo_class(args.algo)
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    if args.algo not in HYPERPARAMS_SAMPLER:
        raise UserError(f"rl_zoo3 has no search space for {args.algo!r}")
    check_env_id(args.env)
    args.tier = resolve_tier(args.tier)
    conf_file = str(Path(args.conf_file).resolve()) if args.conf_file else None
    overrides = parse_overrides(args.hyperparams)
    base = resolve_config(args.algo, args.env, False, conf_file, {})
    env_kwargs = {**(base.get("env_kwargs") or {}), **(overrides.get("env_kwargs") or {}),
                  **parse_key_values(getattr(args, "env_kwargs", None), "--env-kwargs")}
    if env_kwargs:  # fixed, in every trial's block (as findpath train --env-kwargs)
        overrides = {**overrides, "env_kwargs": env_kwargs}
    check_scenario(args.env, args.tier, env_kwargs)
    check_values({**base, **overrides})
    venv = make_vector(args.env, 1, scenario=args.tier, **env_kwargs)
    n_actions = int(venv.single_action_space.shape[0])
    venv.close()
    return {"algo": args.algo, "env": args.env, "tier": args.tier, "seed": int(args.seed),
            "budget": int(args.budget), "n_evaluations": int(args.n_evaluations),
            "eval_freq": int(args.budget // args.n_evaluations),
            "eval_episodes": int(args.eval_episodes), "base": base, "overrides": overrides,
            "n_envs": int({**base, **overrides}.get("n_envs", 1)), "n_actions": n_actions,
            "conf_file": conf_file, "out_default": f"runs/tune/{args.algo}_{args.env}_{tier_slug(args.tier)}"}


def _param_names(settings: dict[str, Any]) -> list[str]:
    """The sampler's parameter names (a dry run on a throw-away in-memory study)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    trial = optuna.create_study().ask()
    sample(settings["algo"], trial, settings["n_actions"], settings["n_envs"])
    return list(trial.params)


def run(args: argparse.Namespace) -> int:
    require_sweep("tune", optuna=True)
    settings = build_settings(args)
    out = output_dir(args.out or settings.pop("out_default"), create=False)
    settings.pop("out_default", None)
    spec = {**{k: v for k, v in settings.items() if k not in ("base", "n_actions")},
            "trials": args.trials, "backend": "optuna" if args.no_ray else "ray"}
    resuming = claim_sweep_dir(out, "tune", spec, "--out")
    columns = _param_names(settings)[:4]
    if args.no_ray:
        records = tune_with_optuna(settings, out, args.trials, columns)
    else:
        restorable = restorable_experiment(out / "tune", resuming)
        with ray_session(args.address):
            records = tune_with_ray(settings, out, restorable, args.trials, args.jobs, columns)
    command = "findpath tune " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    path = write_outputs(settings, out, records, command)
    best = best_record(records)
    print(f"tune: {len(records)} trials, best trial {best['number']} (success rate "
          f"{best[METRIC]}) -> {path}")
    return 0
