"""``findpath tune``: search an algorithm's hyperparameters with Optuna, on Ray Tune or without.

    findpath tune --algo ppo --env FindPath2Point-v0 --trials 50 --budget 200000
    findpath tune --algo sac --env FindPath2Arm-v0 --trials 20 --budget 50000 --no-ray
    findpath train --algo ppo --env FindPath2Point-v0 --conf-file runs/tune/ppo_FindPath2Point-v0_random/ppo.yml

* **Search space**: rl-baselines3-zoo's samplers (``rl_zoo3.hyperparams_opt``, the zoo's
  ``--optimize`` space) on top of the env's block of ``configs/hyperparams/<algo>.yml`` (or
  ``--conf-file``); ``--hyperparams k=v`` fixes keys over both (fixed, not searched).
* **A trial** trains ``--budget`` env steps (``findpath train``'s :func:`agents.train.train`, one
  CPU and one thread) with ``--seed`` on the tier (the env's ``scenario``) and evaluates
  ``--n-evaluations`` times with the EvalCallback (``--eval-episodes`` episodes on its own seeds,
  never the benchmark's held-out ones). Each evaluation's success rate is the intermediate
  result the pruner sees; the objective is the last one's. On-policy algorithms collect whole
  rollouts, so a trial can overrun ``--budget`` by up to one rollout (``n_steps * n_envs``).
* **Search**: Optuna's TPE sampler, seeded by ``--seed``, and successive halving (reduction
  factor :data:`REDUCTION_FACTOR`, first rung at the first evaluation): with Ray through
  ``ray.tune.search.optuna.OptunaSearch`` and Tune's ``ASHAScheduler`` (local Ray or
  ``--address``, :mod:`agents.sweep`); with ``--no-ray`` through Optuna's own study in
  ``<out>/optuna.db`` and its ``SuccessiveHalvingPruner``. Either resumes when rerun.
* **Output** in ``--out``: ``<algo>.yml``, the best complete trial's block (most successes, then
  highest mean reward) in the zoo's layout (``{env id: {key: value}}``, plain zoo keys,
  ``policy_kwargs`` as a string), which ``findpath train --conf-file`` reads; ``trials.json``,
  every trial's parameters, state and results. A table of the trials is shown as it runs.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import shlex
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable

import yaml

from agents.user_input import UserError, at_least, output_dir

#: successive halving keeps the best 1/REDUCTION_FACTOR of the trials at each rung
REDUCTION_FACTOR = 3
#: the Optuna study's name in ``<out>/optuna.db``
STUDY_NAME = "findpath-tune"
#: rl_zoo3 samplers' extra arguments (no hindsight replay here)
SAMPLER_ARGS = {"using_her_replay_buffer": False, "her_kwargs": {}}
#: metric names of the intermediate results
METRIC = "success_rate"


# ---------------------------------------------------------------------- search space
def sample(algo: str, trial, n_actions: int, n_envs: int) -> dict[str, Any]:
    """rl_zoo3's sampled constructor arguments for ``algo`` (``trial``: an Optuna trial, or an
    ``optuna.trial.FixedTrial`` replaying sampled parameters)."""
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    return HYPERPARAMS_SAMPLER[algo](trial, n_actions, n_envs, SAMPLER_ARGS)


def define_space(trial, algo: str, n_actions: int, n_envs: int) -> None:
    """Define-by-run search space for ``OptunaSearch``: the zoo sampler's suggestions."""
    sample(algo, trial, n_actions, n_envs)


def _python(value: Any) -> str:
    """``value`` as the Python source ``findpath train`` parses back (classes as ``nn.X``)."""
    if isinstance(value, type):
        return f"nn.{value.__name__}"
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_python(v)}" for k, v in value.items()) + ")"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_python(v) for v in value) + "]"
    return repr(value)


def _plain(value: Any) -> Any:
    """NumPy scalars as Python numbers (YAML writes those plainly)."""
    return value.item() if hasattr(value, "item") else value


def zoo_block(base: dict[str, Any], sampled: dict[str, Any], params: dict[str, Any],
              overrides: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameter block of one trial in zoo keys: ``base`` (the env's block), then the
    sampled arguments, then ``overrides``. ``policy_kwargs`` are merged into the base's and
    written as a string; an action-noise object as the zoo's ``noise_type``/``noise_std``
    (taken from the raw parameters ``params``)."""
    from agents.train import parse_policy_kwargs

    block = {k: v for k, v in base.items() if k != "residual"}
    for key, value in sampled.items():
        if key == "policy_kwargs":
            block[key] = _python({**parse_policy_kwargs(base.get(key)), **value})
        elif key == "action_noise":
            block["noise_type"], block["noise_std"] = params["noise_type"], float(params["noise_std"])
        elif callable(value):
            raise TypeError(f"sampled {key} is a schedule; findpath tune writes constants only")
        else:
            block[key] = _plain(value)
    block.update(overrides)
    return block


# ---------------------------------------------------------------------- one trial
def trial_block(settings: dict[str, Any], trial) -> dict[str, Any]:
    """The block a trial trains with (``trial``: a live Optuna trial or a FixedTrial)."""
    sampled = sample(settings["algo"], trial, settings["n_actions"], settings["n_envs"])
    return zoo_block(settings["base"], sampled, dict(trial.params), settings["overrides"])


def run_tune_trial(settings: dict[str, Any], block: dict[str, Any],
                   on_evaluation: Callable[[int, float, float], None]) -> None:
    """Train one trial's ``block`` for ``settings['budget']`` steps in a scratch directory,
    through the zoo YAML it would be written as (what is trained is what is written)."""
    from agents.benchmark import train_namespace
    from agents.train import build_config, train, write_config

    with tempfile.TemporaryDirectory(prefix="findpath-tune-") as scratch:
        run_dir = Path(scratch)
        conf = run_dir / "hyperparams.yml"
        conf.write_text(yaml.safe_dump({settings["env"]: block}, sort_keys=False, width=1 << 16))
        config = build_config(train_namespace(
            algo=settings["algo"], env=settings["env"], scenario=settings["tier"],
            seed=settings["seed"], timesteps=settings["budget"], conf_file=str(conf),
            eval_freq=settings["eval_freq"], eval_episodes=settings["eval_episodes"],
            save_freq=settings["budget"], no_progress_bar=True))
        write_config(config, run_dir)
        train(config, run_dir, progress_bar=False, on_evaluation=on_evaluation)


def ray_trial(params: dict[str, Any], settings: dict[str, Any]) -> None:
    """Ray Tune function trainable: one trial, its evaluations reported to Tune."""
    import optuna
    from ray import tune

    from agents.sweep import limit_threads

    limit_threads()
    block = trial_block(settings, optuna.trial.FixedTrial(params))

    def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
        tune.report({"timesteps": timesteps, METRIC: success_rate, "mean_reward": mean_reward})

    run_tune_trial(settings, block, on_evaluation)


# ---------------------------------------------------------------------- the two back-ends
def _record(number: int, state: str, params: dict, latest: dict[str, Any]) -> dict[str, Any]:
    return {"number": number, "state": state, "params": params,
            "timesteps": latest.get("timesteps"), METRIC: latest.get(METRIC),
            "mean_reward": latest.get("mean_reward")}


def _final_steps(settings: dict[str, Any]) -> int:
    return settings["eval_freq"] * settings["n_evaluations"]


def trial_dirname(trial) -> str:
    """Tune trial directory name ``trial<NNNN>_<id>``: NNNN is Tune's 1-based trial counter
    (its ``experiment_tag`` starts with it), the order OptunaSearch sampled them in."""
    return f"trial{int(trial.experiment_tag.split('_')[0]):04d}_{trial.trial_id}"


def _trial_number(result) -> int:
    """The 0-based number of a trial (its directory, :func:`trial_dirname`)."""
    return int(Path(result.path).name[len("trial"):len("trial") + 4]) - 1


def tune_with_ray(settings: dict[str, Any], out: Path, restorable: bool, trials: int,
                  jobs: int | None, columns: list[str]) -> list[dict[str, Any]]:
    """All trials through Ray Tune (OptunaSearch + ASHA); their records."""
    import optuna
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    from agents.sweep import fit_or_restore, progress_reporter

    trainable = tune.with_resources(tune.with_parameters(ray_trial, settings=settings), {"cpu": 1})

    def make_tuner():
        space = functools.partial(define_space, algo=settings["algo"],
                                  n_actions=settings["n_actions"], n_envs=settings["n_envs"])
        # metric and mode given to both: a define-by-run OptunaSearch ignores TuneConfig's
        searcher = OptunaSearch(space=space, metric=METRIC, mode="max",
                                sampler=optuna.samplers.TPESampler(seed=settings["seed"]))
        scheduler = ASHAScheduler(time_attr="timesteps", metric=METRIC, mode="max",
                                  max_t=_final_steps(settings), grace_period=settings["eval_freq"],
                                  reduction_factor=REDUCTION_FACTOR)
        return tune.Tuner(
            trainable,
            tune_config=tune.TuneConfig(search_alg=searcher, scheduler=scheduler,
                                        num_samples=trials, max_concurrent_trials=jobs,
                                        reuse_actors=True, trial_dirname_creator=trial_dirname),
            run_config=tune.RunConfig(
                name="tune", storage_path=str(out.resolve()), verbose=1,
                progress_reporter=progress_reporter(
                    columns, {"timesteps": "steps", METRIC: "success", "mean_reward": "reward"})))

    results = fit_or_restore(out / "tune", restorable, trainable, make_tuner)
    records = []
    for r in sorted(results, key=_trial_number):
        latest = r.metrics or {}
        if r.error is not None:
            state = "FAIL"
        elif (latest.get("timesteps") or 0) < _final_steps(settings):
            state = "PRUNED"
        else:
            state = "COMPLETE"
        records.append(_record(_trial_number(r), state, dict(r.config), latest))
    return records


class ProgressTable:
    """A rich table of the trials of an Optuna study, redrawn as results come in."""

    def __init__(self, columns: list[str]):
        from rich.console import Console
        from rich.live import Live

        self.columns, self.rows = columns, {}
        # a log file or pipe has no width: a wide one rather than rich's 80 columns of ellipses
        console = Console() if sys.stdout.isatty() else Console(width=150)
        self.live = Live(self._render(), refresh_per_second=2, console=console)

    def _render(self):
        from rich.table import Table

        table = Table(title="findpath tune (Optuna)")
        for name in ("trial", "state", "steps", "success", "reward", *self.columns):
            table.add_column(name)
        for number, row in sorted(self.rows.items()):
            table.add_row(str(number), row["state"], str(row.get("timesteps", "")),
                          _fmt(row.get(METRIC)), _fmt(row.get("mean_reward")),
                          *(_fmt(row["params"].get(c)) for c in self.columns))
        return table

    def update(self, number: int, **values) -> None:
        self.rows.setdefault(number, {"state": "RUNNING", "params": {}}).update(values)
        self.live.update(self._render())


def _fmt(value) -> str:
    if value is None:
        return ""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def tune_with_optuna(settings: dict[str, Any], out: Path, trials: int,
                     columns: list[str]) -> list[dict[str, Any]]:
    """All trials in this process, through an Optuna study in ``<out>/optuna.db``; records."""
    import optuna

    from agents.sweep import limit_threads

    limit_threads()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.create_study(
            study_name=STUDY_NAME, storage=f"sqlite:///{out.resolve() / 'optuna.db'}",
            load_if_exists=True, direction="maximize",
            sampler=optuna.samplers.TPESampler(seed=settings["seed"]),
            pruner=optuna.pruners.SuccessiveHalvingPruner(
                min_resource=settings["eval_freq"], reduction_factor=REDUCTION_FACTOR))
    except Exception as exc:  # noqa: BLE001  (whatever a damaged database raises)
        raise UserError(f"cannot open the Optuna study in {str(out / 'optuna.db')!r} (corrupt?): "
                        f"{str(exc).splitlines()[0]}") from None
    table = ProgressTable(columns)
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED,
                optuna.trial.TrialState.FAIL)

    def objective(trial) -> float:
        block = trial_block(settings, trial)
        latest: dict[str, Any] = {}
        table.update(trial.number, params=dict(trial.params))

        def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
            latest.update(timesteps=timesteps, success_rate=success_rate, mean_reward=mean_reward)
            trial.set_user_attr("timesteps", timesteps)
            trial.set_user_attr("mean_reward", mean_reward)
            table.update(trial.number, **latest)
            trial.report(success_rate, timesteps)
            if trial.should_prune():
                raise optuna.TrialPruned()

        run_tune_trial(settings, block, on_evaluation)
        return latest[METRIC]

    def finished_trial(study, trial) -> None:
        table.update(trial.number, state=trial.state.name)

    done = 0
    for t in study.get_trials(deepcopy=False):  # an earlier invocation's trials (resume)
        done += t.state in finished
        table.update(t.number, state=t.state.name, params=dict(t.params),
                     timesteps=t.user_attrs.get("timesteps"), mean_reward=t.user_attrs.get("mean_reward"),
                     **{METRIC: t.value})
    with table.live:
        study.optimize(objective, n_trials=max(trials - done, 0), catch=(UserError, ValueError),
                       callbacks=[finished_trial])
    print()
    records = []
    for t in study.get_trials(deepcopy=False):
        latest = {"timesteps": t.user_attrs.get("timesteps"), "mean_reward": t.user_attrs.get("mean_reward"),
                  METRIC: t.value if t.value is not None else
                  (t.intermediate_values[max(t.intermediate_values)] if t.intermediate_values else None)}
        records.append(_record(t.number, t.state.name, dict(t.params), latest))
    return records


# ---------------------------------------------------------------------- results
def best_record(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The complete trial with the highest success rate, then mean reward (a
    :class:`UserError` if no trial completed)."""
    def key(r: dict[str, Any]) -> tuple[float, float]:
        def num(v):
            return v if isinstance(v, (int, float)) and not math.isnan(v) else -math.inf
        return num(r[METRIC]), num(r["mean_reward"])

    complete = [r for r in records if r["state"] == "COMPLETE"]
    if not complete:
        states = sorted({r["state"] for r in records})
        raise UserError(f"no trial completed ({len(records)} trials, states {states}); "
                        "see trials.json, raise --trials or --budget")
    return max(complete, key=key)


def write_outputs(settings: dict[str, Any], out: Path, records: list[dict[str, Any]],
                  command: str) -> Path:
    """``<out>/<algo>.yml`` (the best trial's block, zoo layout) and ``<out>/trials.json``."""
    import optuna

    from findpath_env.records import atomic_write, provenance

    best = best_record(records)
    block = trial_block(settings, optuna.trial.FixedTrial(best["params"]))
    header = provenance(command)
    note = (f"# {command}\n# best of {len(records)} trials: trial {best['number']}, success rate "
            f"{best[METRIC]} (mean reward {best['mean_reward']}) after {best['timesteps']} steps "
            f"on the EvalCallback's episodes\n# commit {header.get('commit')}\n")
    path = out / f"{settings['algo']}.yml"
    atomic_write(path, note + yaml.safe_dump({settings["env"]: block}, sort_keys=False, width=1 << 16))
    atomic_write(out / "trials.json", json.dumps(
        {"provenance": header, "settings": {k: v for k, v in settings.items() if k != "base"},
         "best": best, "trials": records}, indent=1))
    return path


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    from agents.sweep import add_address_argument

    from agents.model_io import ALGO_NAMES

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
    from agents.benchmark import resolve_tier, tier_slug
    from agents.model_io import algo_class
    from agents.train import check_values, parse_overrides, resolve_config
    from agents.vec_adapter import check_env_id, check_scenario, make_vector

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
    check_scenario(args.env, args.tier)
    conf_file = str(Path(args.conf_file).resolve()) if args.conf_file else None
    overrides = parse_overrides(args.hyperparams)
    base = resolve_config(args.algo, args.env, False, conf_file, {})
    check_values({**base, **overrides})
    venv = make_vector(args.env, 1, scenario=args.tier)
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
    from agents.sweep import claim_sweep_dir, ray_session, require_sweep, restorable_experiment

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
