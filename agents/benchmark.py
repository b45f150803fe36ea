"""``findpath benchmark``: train every baseline, evaluate it on held-out episodes, write the table.

    findpath benchmark --timesteps 30000 --seeds 3 --eval-episodes 500
    findpath benchmark --tiers random,random-hard --address auto      # on a running Ray cluster
    findpath benchmark --local --algos bc,dagger,bc-ppo --seeds 5     # without Ray, one run at a time

Policies: ``ppo``, ``sac``, ``td3`` from scratch, ``residual-ppo``, ``residual-sac``,
``residual-td3`` on the expert, and ``bc``, ``dagger``, ``bc-ppo`` learnt from it
(:mod:`agents.imitation`), on each env and tier (the env's ``scenario``, default ``random``),
``--seeds`` seeds each. Each run's budget is its hyperparameter block's ``n_timesteps`` unless
``--timesteps`` is given (BC and DAgger are sized by epochs and rounds, not steps). Steps:

1. **train** each (policy, env, tier, seed) as one Ray Tune trial (:func:`benchmark_trial`, one
   CPU, one thread, :mod:`agents.sweep`): ``findpath train``'s :func:`agents.train.train` in a
   scratch directory, each SB3 checkpoint reported to Tune as the trial's checkpoint, the
   EvalCallback's success rate as its intermediate result; then the held-out evaluation of its
   ``best_model.zip``. The Tune experiment lives in ``<runs-dir>/tune``: rerunning the same
   command resumes it (``Tuner.restore``), finished trials kept, interrupted ones restarted
   from their last checkpoint. Each trial's final checkpoint (models, EvalCallback log,
   TensorBoard log, held-out table) is copied to ``<runs-dir>/<policy>/<env>/<tier>/seed<k>/``.
   ``--local`` runs the same trials (:func:`run_trial`) one after another in this process into
   those directories, without Ray: a finished run is kept, an interrupted one continues from its
   last checkpoint, so seeds, policies or tiers can be added to a runs directory later (a run
   trained with other settings is refused, naming them);
2. **evaluate** each run's ``best_model.zip`` (the EvalCallback's evaluation on its own seeds
   with the highest success rate, ties broken by mean reward) on
   ``--eval-episodes`` held-out episodes: reset seeds from :data:`HELDOUT_SEED`, disjoint from
   training seeds (``seed + i``, i < n_envs) and EvalCallback seeds (``1e6 + seed + i``); the same
   episodes for every policy, and for the expert's rows (closed loop, and zero-order hold);
3. **report**: ``benchmark.json`` (a list of rows, pooled over seeds, with 95 % bootstrap CIs
   and per-seed success rates, and every trial's final Tune result), ``benchmark.md`` (table,
   budgets, wall times) and ``learning_curves_<env>[_<tier>].png`` (EvalCallback success rate vs
   steps, mean over seeds with a bootstrap CI across seeds); each policy/env/tier's model with the
   best EvalCallback evaluation (success rate, then reward) is copied to ``models/<policy>_<env>[_<tier>].zip``; the row's
   ``model_metrics`` are that model's own held-out metrics, which
   ``findpath eval --policy models/<x>.zip --episodes E --seed HELDOUT_SEED`` reproduces exactly;
   ``aggregate.json``/``.md``/``.png`` (:mod:`agents.aggregate`): rliable's IQM, median, mean and
   optimality gap of the per-seed held-out success with stratified bootstrap CIs, and
   performance profiles.

Nothing is tuned on the held-out episodes: hyperparameters live in ``configs/hyperparams``
(``findpath tune`` searches them on the EvalCallback's episodes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shlex
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from agents.user_input import UserError, at_least, output_dir

#: what ``findpath train --algo`` learns from the expert's demonstrations (agents/imitation.py)
IMITATION_POLICIES = ("bc", "dagger", "bc-ppo")
POLICIES = ("ppo", "sac", "td3", "residual-ppo", "residual-sac", "residual-td3") + IMITATION_POLICIES
ENVS = ("FindPath2Point-v0", "FindPath2Arm-v0")
#: the tier every env has: its packaged random scenario distribution
DEFAULT_TIER = "random"
#: first reset seed of the held-out episodes (sub-env i of the evaluation gets HELDOUT_SEED + i)
HELDOUT_SEED = 2_000_000
#: the committed model's own held-out metrics in each row (what ``findpath eval`` reproduces)
MODEL_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
                 "time_to_target", "min_clearance", "return")
#: metrics copied into each row (value and ``_ci``)
ROW_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
               "time_to_target", "path_ratio", "min_clearance", "control_effort",
               "liapunov_increase_share", "return")
#: a finished trial's record in its final checkpoint (re-reported as it is if restored)
DONE_NAME = "done.json"
#: the file of a gathered run naming the Tune checkpoint it was copied from
SOURCE_NAME = "tune_checkpoint.txt"
@dataclass(frozen=True)
class Run:
    """One trial of the sweep: a policy trained on an env's tier with one seed."""
    policy: str
    env: str
    tier: str
    seed: int

    @property
    def algo(self) -> str:
        return self.policy.removeprefix("residual-")

    @property
    def residual(self) -> bool:
        return self.policy.startswith("residual-")

    @property
    def imitation(self) -> bool:
        return self.policy in IMITATION_POLICIES

    @property
    def steps_sized(self) -> bool:
        """Trained for a number of env steps under an EvalCallback (all but BC and DAgger, which
        are sized by epochs and rounds)."""
        return self.policy not in ("bc", "dagger")

    def dir(self, runs: Path) -> Path:
        return runs / self.policy / self.env / tier_slug(self.tier) / f"seed{self.seed}"


def model_file(run_dir: Path) -> Path:
    """The model a run is scored by: ``best_model.zip`` (chosen by its EvalCallback) if it has
    one, else ``final_model.zip`` (BC and DAgger, which have no EvalCallback)."""
    best = run_dir / "best_model.zip"
    return best if best.exists() else run_dir / "final_model.zip"


def tier_slug(tier: str) -> str:
    """``tier`` as one path component (a scenario YAML path keeps its file name's stem)."""
    name = Path(tier).stem if tier.endswith((".yaml", ".yml")) else tier
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name)


def resolve_tier(tier: str) -> str:
    """A tier that names a scenario file as an absolute path (trials run in other directories)."""
    return str(Path(tier).resolve()) if Path(tier).is_file() else tier


def _suffix(env: str, tier: str) -> str:
    """``<env>`` for the default tier, ``<env>_<tier>`` otherwise (file names of models, plots)."""
    return env if tier == DEFAULT_TIER else f"{env}_{tier_slug(tier)}"


def _split(value: str, allowed: tuple[str, ...], what: str) -> list[str]:
    items = [v.strip() for v in value.split(",") if v.strip()]
    bad = [v for v in items if v not in allowed]
    if bad or not items:
        raise UserError(f"unknown {what} {bad or value!r}; choose from {list(allowed)}")
    return items


# ---------------------------------------------------------------------- one trial
def heldout_name(episodes: int, seed: int) -> str:
    return f"heldout_{episodes}_{seed}.npz"


def train_namespace(**values: Any) -> argparse.Namespace:
    """``findpath train``'s arguments: its parser's defaults, then ``values``."""
    from agents import train_command

    parser = argparse.ArgumentParser()
    train_command.add_arguments(parser)
    args = parser.parse_args([])
    for key, value in values.items():
        if not hasattr(args, key):
            raise KeyError(f"findpath train has no argument {key!r}")
        setattr(args, key, value)
    return args


def run_trial(spec: dict[str, Any], run_dir: Path,
              on_checkpoint: Callable[[int], None] | None = None,
              on_evaluation: Callable[[int, float, float], None] | None = None) -> dict[str, Any]:
    """Train (or continue from ``run_dir``'s checkpoint) the run ``spec`` describes (keys
    ``policy env tier seed timesteps eval_freq callback_episodes save_freq conf_file
    eval_episodes``) into ``run_dir``, then evaluate its best model on the held-out episodes.
    The held-out summary. What a Tune trial runs; the same without Ray gives the same numbers."""
    from agents.train import build_config, read_config, train, write_config

    run = Run(spec["policy"], spec["env"], spec["tier"], int(spec["seed"]))
    if (run_dir / "final_model.zip").exists():
        check_settings(run, run_dir, spec)
    elif run.imitation and not (run_dir / "checkpoint.json").exists():
        from agents.imitation import run as run_imitation

        run_imitation(train_namespace(
            algo=run.algo, env=run.env, scenario=run.tier, seed=run.seed, out=str(run_dir),
            timesteps=(spec["timesteps"] or None) if run.steps_sized else None,
            eval_freq=spec["eval_freq"], eval_episodes=spec["callback_episodes"],
            save_freq=spec["save_freq"], no_progress_bar=True))
    else:
        resume = (run_dir / "checkpoint.json").exists()
        if resume:
            config = read_config(run_dir)
        else:
            config = build_config(train_namespace(
                algo=run.algo, env=run.env, scenario=run.tier, seed=run.seed,
                timesteps=spec["timesteps"] or None, residual=run.residual,
                conf_file=spec["conf_file"], eval_freq=spec["eval_freq"],
                eval_episodes=spec["callback_episodes"], save_freq=spec["save_freq"],
                no_progress_bar=True)).replace(
                command=f"findpath benchmark trial {run.policy} {run.env} {run.tier} seed {run.seed}")
            write_config(config, run_dir)
        train(config, run_dir, resume=resume, progress_bar=False, on_checkpoint=on_checkpoint,
              on_evaluation=on_evaluation)
    summary, _ = _evaluated(run_dir, str(model_file(run_dir)), run.env, run.tier,
                            spec["eval_episodes"], HELDOUT_SEED)
    return summary


#: what a run's ``config.yml`` records of the protocol a row's seeds must share
PROTOCOL_KEYS = ("n_timesteps", "eval_freq", "eval_episodes")


def protocol(run_dir: Path) -> dict[str, Any]:
    """``n_timesteps``, ``eval_freq``, ``eval_episodes`` of a run (None each for BC and DAgger,
    which have neither a step budget nor an EvalCallback)."""
    config = _read_yaml(run_dir / "config.yml")
    if "imitation" in config:  # BC's or DAgger's config (bc-ppo's is its PPO run's)
        return dict.fromkeys(PROTOCOL_KEYS)
    return {k: config.get(k) for k in PROTOCOL_KEYS}


def budget(run: Run, spec: dict[str, Any]) -> int | None:
    """The env steps ``spec`` gives ``run``: ``--timesteps``, else its hyperparameter block's."""
    from agents.train import resolve_config

    if not run.steps_sized:
        return None
    if spec["timesteps"]:
        return int(spec["timesteps"])
    if run.policy == "bc-ppo":
        block = resolve_config("bc", run.env, False, None, {}).get("ppo") or {}
        if "n_timesteps" in block:
            return int(block["n_timesteps"])
    return int(resolve_config(run.algo, run.env, run.residual, spec["conf_file"], {})["n_timesteps"])


def check_settings(run: Run, run_dir: Path, spec: dict[str, Any]) -> None:
    """A :class:`UserError` if the finished run in ``run_dir`` was trained with other settings
    than ``spec`` asks for (its ``config.yml``): a row pools only runs of one protocol."""
    if not run.steps_sized:
        return  # no step budget, no EvalCallback: nothing of spec applies
    config = protocol(run_dir)
    wanted = {"n_timesteps": budget(run, spec), "eval_freq": spec["eval_freq"],
              "eval_episodes": spec["callback_episodes"]}
    other = {k: (config[k], v) for k, v in wanted.items() if config[k] != v}
    if other:
        raise UserError(f"{run_dir} was trained with {', '.join(f'{k} {a}' for k, (a, _) in other.items())}"
                        f", not {', '.join(f'{k} {b}' for k, (_, b) in other.items())}: use its "
                        "settings or another --runs-dir")
    check_hyperparameters(run, run_dir, spec["conf_file"])


def check_hyperparameters(run: Run, run_dir: Path, conf_file: str | None) -> None:
    """A :class:`UserError` if the run in ``run_dir`` was trained with other hyperparameters than
    ``conf_file`` (None: the packaged YAML) gives it, the step budget aside (``check_settings``
    checks that): a report names the file its rows were trained with. BC, DAgger and BC + PPO
    take theirs from ``bc.yml`` whatever ``--conf-file`` says, and are not checked."""
    from agents.train import resolve_config

    if run.imitation:
        return
    trained = dict(_read_yaml(run_dir / "config.yml").get("hyperparams") or {})
    wanted = resolve_config(run.algo, run.env, run.residual, conf_file, {})
    other = sorted(k for k in set(trained) | set(wanted)
                   if k != "n_timesteps" and trained.get(k) != wanted.get(k))
    if other:
        source = conf_file_label(conf_file) or f"configs/hyperparams/{run.algo}.yml"
        found = ", ".join(f"{k} {trained.get(k)!r}, not {wanted.get(k)!r}" for k in other)
        raise UserError(f"{run_dir} was trained with other hyperparameters than {source} gives "
                        f"{run.policy} on {run.env}: {found} (pass its --conf-file, or use "
                        "another --runs-dir)")


def _drop_resume_state(run_dir: Path) -> None:
    """A finished run needs no resume state (model, replay buffer): keep the final checkpoint small."""
    shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    (run_dir / "checkpoint.json").unlink(missing_ok=True)


def benchmark_trial(spec: dict[str, Any]) -> None:
    """Ray Tune function trainable: one (policy, env, tier, seed) of the sweep.

    Runs in a scratch directory restored from the trial's last Tune checkpoint (if any):
    reports ``timesteps``, ``success_rate`` and ``mean_reward`` after each EvalCallback
    evaluation, the SB3 checkpoint as the Tune checkpoint after each save, and finally the
    held-out metrics (``heldout_<metric>``) with ``finished = 1`` and the whole run directory."""
    from ray import tune

    from agents.sweep import limit_threads
    from findpath_env.records import atomic_write

    limit_threads()
    with tempfile.TemporaryDirectory(prefix="findpath-trial-") as scratch:
        run_dir = Path(scratch) / "run"
        restored = tune.get_checkpoint()
        if restored is not None:
            restored.to_directory(str(run_dir))
        run_dir.mkdir(exist_ok=True)
        done = run_dir / DONE_NAME
        if done.exists():  # restored from its final checkpoint: already finished, nothing to run
            tune.report(json.loads(done.read_text()),
                        checkpoint=tune.Checkpoint.from_directory(str(run_dir)))
            return
        pointer = run_dir / "checkpoint.json"
        resumed_from = json.loads(pointer.read_text())["timesteps"] if pointer.exists() else 0
        latest: dict[str, Any] = {"timesteps": resumed_from, "success_rate": math.nan,
                                  "mean_reward": math.nan, "finished": 0}

        def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
            latest.update(timesteps=timesteps, success_rate=success_rate, mean_reward=mean_reward)
            tune.report(dict(latest))

        def on_checkpoint(timesteps: int) -> None:
            latest["timesteps"] = timesteps
            tune.report(dict(latest), checkpoint=tune.Checkpoint.from_directory(str(run_dir)))

        summary = run_trial(spec, run_dir, on_checkpoint, on_evaluation)
        _drop_resume_state(run_dir)
        final = {**latest, **{f"heldout_{m}": summary[m] for m in MODEL_METRICS},
                 "finished": 1, "finished_at": time.time(),
                 "resumed_from_timesteps": resumed_from}
        atomic_write(done, json.dumps(final))
        tune.report(final, checkpoint=tune.Checkpoint.from_directory(str(run_dir)))


def trial_dirname(trial) -> str:
    """Tune trial directory name: ``<policy>_<env>_<tier>_seed<k>_<trial id>``."""
    c = trial.config
    return f"{c['policy']}_{c['env']}_{tier_slug(c['tier'])}_seed{c['seed']}_{trial.trial_id}"


# ---------------------------------------------------------------------- the sweep
def sweep_spec(args: argparse.Namespace) -> dict[str, Any]:
    """What identifies a sweep (its marker): changing any of it needs another ``--runs-dir``.
    ``--eval-episodes`` is not in it: a changed count is evaluated afresh by the driver."""
    return {"policies": args.algos, "envs": args.envs, "tiers": args.tiers, "seeds": args.seeds,
            "timesteps": args.timesteps, "eval_freq": args.eval_freq,
            "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
            "conf_file": args.conf_file}


def run_sweep(args: argparse.Namespace, runs: Path, restorable: bool) -> list[Any]:
    """All trials through Ray Tune (fresh or resumed); the finished trials' ``Result``s.
    A :class:`UserError` listing the trials that failed or were interrupted."""
    from ray import tune

    from agents.sweep import fit_or_restore, progress_reporter

    trainable = tune.with_resources(benchmark_trial, {"cpu": 1})
    settings = {"timesteps": args.timesteps, "eval_freq": args.eval_freq,
                "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
                "conf_file": args.conf_file, "eval_episodes": args.eval_episodes}

    def make_tuner():
        space = {"policy": tune.grid_search(args.algos), "env": tune.grid_search(args.envs),
                 "tier": tune.grid_search(args.tiers),
                 "seed": tune.grid_search(list(range(args.seeds))), **settings}
        return tune.Tuner(
            trainable, param_space=space,
            tune_config=tune.TuneConfig(max_concurrent_trials=args.jobs, reuse_actors=True,
                                        trial_dirname_creator=trial_dirname),
            run_config=tune.RunConfig(
                name="tune", storage_path=str(runs.resolve()), verbose=1,
                checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
                failure_config=tune.FailureConfig(max_failures=1),
                progress_reporter=progress_reporter(
                    ["policy", "env", "tier", "seed"],
                    {"timesteps": "steps", "success_rate": "eval success",
                     "heldout_success_rate": "held-out success"})))

    results = fit_or_restore(runs / "tune", restorable, trainable, make_tuner)
    unfinished = [r for r in results if r.error is not None or not (r.metrics or {}).get("finished")]
    if unfinished:
        names = ", ".join(Path(r.path).name for r in unfinished[:5])
        raise UserError(f"{len(unfinished)} of {len(results)} trial(s) did not finish ({names}"
                        f"{', ...' if len(unfinished) > 5 else ''}; errors in their error.txt "
                        f"under {runs / 'tune'}); rerun the same command to resume them")
    return list(results)


def gather(results: list[Any], runs: Path) -> list[dict[str, Any]]:
    """Copy each trial's final checkpoint to its run directory (once) and return the trials'
    records for ``benchmark.json``: the run, the Tune trial directory and final result."""
    from findpath_env.records import atomic_write

    records = []
    for result in results:
        c = result.config
        run = Run(c["policy"], c["env"], c["tier"], int(c["seed"]))
        dest = run.dir(runs)
        source = str(result.checkpoint.path)
        if not (dest / SOURCE_NAME).exists() or (dest / SOURCE_NAME).read_text() != source:
            staging = dest.with_name(f".{dest.name}.tmp")
            shutil.rmtree(staging, ignore_errors=True)
            result.checkpoint.to_directory(str(staging))
            atomic_write(staging / SOURCE_NAME, source)
            shutil.rmtree(dest, ignore_errors=True)
            os.replace(staging, dest)
        metrics = {k: v for k, v in result.metrics.items() if k != "config"}
        records.append({"policy": run.policy, "env": run.env, "tier": run.tier, "seed": run.seed,
                        "run_dir": str(dest), "tune_trial_dir": str(result.path),
                        "result": metrics})
    return records


# ---------------------------------------------------------------------- evaluation
def _evaluated(path: Path, policy: str, env: str, tier: str, episodes: int, seed: int):
    """``(summary, table)`` of a held-out evaluation cached in ``path``, computed if missing."""
    from agents.evaluate import evaluate, load_table, save_table

    cache = path / heldout_name(episodes, seed)
    if cache.exists():
        return load_table(cache)
    summary, table = evaluate(policy, env, tier, episodes, seed)
    save_table(cache, summary, table)
    return summary, table


def _curve(run_dirs: list[Path]) -> dict[str, list] | None:
    """EvalCallback success rate (reward if no success recorded) over seeds: mean and CI."""
    from agents.metrics import bootstrap_ci

    curves = []
    for d in run_dirs:
        log = d / "evaluations.npz"
        if not log.exists():
            continue
        with np.load(log) as data:
            key = "successes" if "successes" in data and data["successes"].size else "results"
            curves.append((data["timesteps"], data[key].mean(axis=1), key))
    if not curves:
        return None
    n = min(len(c[0]) for c in curves)
    steps = curves[0][0][:n]
    values = np.stack([c[1][:n] for c in curves])
    rng = np.random.default_rng(0)
    ci = [bootstrap_ci(values[:, j], rng) for j in range(n)] if len(curves) > 1 else \
        [(v, v) for v in values[0]]
    return {"timesteps": steps.tolist(), "mean": values.mean(axis=0).tolist(),
            "lo": [c[0] for c in ci], "hi": [c[1] for c in ci], "quantity": curves[0][2]}


def _best_dir(run_dirs: list[Path]) -> Path:
    """The seed whose EvalCallback (not held-out) evaluations reached the best success rate, ties
    broken by mean reward (:func:`agents.train.best_evaluation`, the order each run's
    ``best_model.zip`` was chosen by); the first seed if no run has evaluations (BC, DAgger:
    nothing but the held-out episodes would rank them, and those are not for choosing)."""
    from agents.train import best_evaluation

    def best(d: Path) -> tuple[float, float]:
        log = d / "evaluations.npz"
        if not log.exists():
            return (-np.inf, -np.inf)
        with np.load(log) as data:
            found = best_evaluation(data)
        return (-np.inf, -np.inf) if found is None else found[1]
    return max(run_dirs, key=best)


def _row(policy: str, env: str, tier: str, summary: dict, seeds: list[int],
         extra: dict[str, Any]) -> dict:
    row: dict[str, Any] = {"policy": policy, "env": env, "tier": tier, "seeds": seeds,
                           "episodes": summary["episodes"]}
    for m in ROW_METRICS:
        row[m], row[f"{m}_ci"] = summary[m], summary[f"{m}_ci"]
    row["violation_rate_by_type"] = summary["violation_rate_by_type"]
    row.update(extra)
    return row


def report_rows(runs_list: list[Run], runs: Path, out: Path, args) -> tuple[list[dict], dict]:
    """Evaluate everything (cached) and build the rows and learning curves."""
    from agents.metrics import EpisodeTable, summarize

    rows, curves = [], {}
    for env in args.envs:
        for tier in args.tiers:
            for expert in ("expert", "expert-zoh"):
                summary, _ = _evaluated(runs / expert / env / tier_slug(tier), expert, env, tier,
                                        args.eval_episodes, HELDOUT_SEED)
                rows.append(_row(expert, env, tier, summary, [], {"model": None}))
            for policy in args.algos:
                group = [r for r in runs_list if (r.policy, r.env, r.tier) == (policy, env, tier)]
                rows.append(_policy_row(group, runs, out, args.eval_episodes))
                curves[(policy, env, tier)] = _curve([r.dir(runs) for r in group])
    return rows, curves


def _policy_row(group: list[Run], runs: Path, out: Path, episodes: int) -> dict:
    """The row of one policy on one env and tier: held-out metrics pooled over its seeds."""
    from agents.metrics import EpisodeTable, summarize
    from findpath_env.records import atomic_path

    first = group[0]
    dirs = [r.dir(runs) for r in group]
    protocols = [protocol(d) for d in dirs]
    if any(p != protocols[0] for p in protocols):
        odd = next(d for d, p in zip(dirs, protocols) if p != protocols[0])
        raise UserError(f"the runs of {first.policy} on {first.env} ({first.tier}) were trained "
                        f"differently: {dirs[0]} with {protocols[0]}, {odd} with "
                        f"{protocols[dirs.index(odd)]}; a row pools one protocol")
    evaluated = [_evaluated(d, str(model_file(d)), first.env, first.tier, episodes,
                            HELDOUT_SEED) for d in dirs]
    pooled = summarize(EpisodeTable.concatenate([t for _, t in evaluated]), seed=0)
    best = _best_dir(dirs)
    best_summary = evaluated[dirs.index(best)][0]
    model = out / "models" / f"{first.policy}_{_suffix(first.env, first.tier)}.zip"
    with atomic_path(model) as tmp:
        shutil.copyfile(model_file(best), tmp)
    wall = [json.loads((d / "wall_time.json").read_text())["seconds"]
            if (d / "wall_time.json").exists() else None for d in dirs]
    cfg = _read_yaml(dirs[0] / "config.yml")
    return _row(first.policy, first.env, first.tier, pooled, [r.seed for r in group], {
        "success_rate_per_seed": [s["success_rate"] for s, _ in evaluated],
        "model": str(model), "model_seed": group[dirs.index(best)].seed,
        "model_metrics": {m: best_summary[m] for m in MODEL_METRICS},
        "timesteps": cfg.get("n_timesteps"), "n_envs": cfg.get("n_envs"),
        "updates_per_transition": _run_updates(first, cfg),
        "callback": {"eval_freq": protocols[0]["eval_freq"],
                     "eval_episodes": protocols[0]["eval_episodes"]},
        "train_wall_time_s": wall,
    })


def _run_updates(run: Run, cfg: dict) -> float | None:
    """Gradient steps per transition of a trained run (its ``config.yml``), None for BC and
    DAgger (no env steps) and for a config without hyperparameters."""
    from agents.train import updates_per_transition

    if not run.steps_sized or not cfg.get("hyperparams"):
        return None
    # bc-ppo's config.yml is its PPO run's (algo: ppo)
    return updates_per_transition(cfg.get("algo", run.algo), cfg["hyperparams"],
                                  int(cfg.get("n_envs") or 1))


def _read_yaml(path: Path) -> dict:
    import yaml

    return yaml.safe_load(path.read_text()) if path.exists() else {}


# ---------------------------------------------------------------------- writing
def _fmt(v, ci, digits=3) -> str:
    if v is None:
        return "–"
    return f"{v:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _types(row: dict) -> str:
    """`` (extension 0.40, links 0.10)``: the violation types of a row, most frequent first."""
    types = sorted(row["violation_rate_by_type"].items(), key=lambda kv: -kv[1])
    return f" ({', '.join(f'{k} {v:.2f}' for k, v in types)})" if types else ""


def conf_file_label(conf_file: str | None) -> str | None:
    """``--conf-file`` as the report names it: relative to the working directory when inside it
    (``configs/hyperparams/ppo_steered.yml``), else as resolved; None for the packaged files."""
    if not conf_file:
        return None
    path = Path(conf_file)
    try:
        return path.relative_to(Path.cwd()).as_posix()
    except ValueError:
        return path.as_posix()


def _updates(value: float | None) -> str:
    """Gradient steps per transition as a report cell: ``1``, ``1/8``, ``0.0195``; ``–`` if none."""
    if value is None:
        return "–"
    inverse = 1.0 / value if value > 0 else 0.0
    if value < 1 and abs(inverse - round(inverse)) < 1e-9:
        return f"1/{round(inverse)}"
    return f"{value:.3g}"


def write_markdown(rows: list[dict], out: Path, header: dict, budget: dict, pngs: list[str]) -> None:
    from findpath_env.records import atomic_write

    lines = ["# RL baselines against the Liapunov expert", "", header["markdown"], "",
             f"Budget: {budget['timesteps']} env steps per run (0: the YAML's n_timesteps), "
             f"seeds {budget['seeds']}, {budget['eval_episodes']} held-out episodes per model "
             f"(reset seeds from {HELDOUT_SEED}), tiers {', '.join(budget['tiers'])} (the env's "
             f"scenario), {budget['trials']} Ray Tune trials, sweep wall time "
             f"{budget['wall_time_s']:.0f} s (this invocation). "
             "Rates and means pooled over seeds, 95 % bootstrap CIs over episodes. `expert` is the "
             "Liapunov law in closed loop (per RK4 stage, the paper's integration); `expert-zoh` "
             "holds it over each env step, as a policy does."
             + (f" Hyperparameters: `{budget['conf_file']}` for every trained row, not the "
                "packaged `configs/hyperparams/<algo>.yml`." if budget.get("conf_file") else ""), "",
             "| policy | env | tier | success | collision | violation (any) | trap | timeout | time to target "
             "| path ratio | min clearance | dL/dt>0 share | per-seed success | steps "
             "| updates/transition | train s/run |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        seeds = ", ".join(f"{s:.2f}" for s in r.get("success_rate_per_seed", []))
        wall = [w for w in r.get("train_wall_time_s", []) if w is not None]
        lines.append(
            f"| {r['policy']} | {r['env']} | {r['tier']} | {_fmt(r['success_rate'], r['success_rate_ci'], 2)} | "
            f"{_fmt(r['collision_rate'], r['collision_rate_ci'], 2)} | "
            f"{_fmt(r['violation_rate'], r['violation_rate_ci'], 2)}{_types(r)} | "
            f"{_fmt(r['trap_rate'], r['trap_rate_ci'], 2)} | "
            f"{_fmt(r['timeout_rate'], r['timeout_rate_ci'], 2)} | "
            f"{_fmt(r['time_to_target'], r['time_to_target_ci'], 1)} | "
            f"{_fmt(r['path_ratio'], r['path_ratio_ci'], 2)} | "
            f"{_fmt(r['min_clearance'], r['min_clearance_ci'], 3)} | "
            f"{_fmt(r['liapunov_increase_share'], r['liapunov_increase_share_ci'], 2)} | "
            f"{seeds or '–'} | {r.get('timesteps') or '–'} | "
            f"{_updates(r.get('updates_per_transition'))} | "
            f"{(sum(wall) / len(wall)) if wall else 0:.0f} |")
    lines += ["", "Learning curves (EvalCallback on its own seeds, mean over seeds, 95 % CI):", ""]
    lines += [f"![{p}]({p})" for p in pngs]
    atomic_write(out / "benchmark.md", "\n".join(lines) + "\n")


def plot_curves(curves: dict, out: Path, envs: list[str], tiers: list[str], header: dict
                ) -> list[str]:
    """One figure per env and tier: each policy's EvalCallback curve with its CI band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from findpath_env.records import atomic_write_bytes
    from findpath_env.render import figure_png

    names = []
    for env in envs:
        for tier in tiers:
            if not any(c is not None and (e, t) == (env, tier) for (_, e, t), c in curves.items()):
                continue  # no policy with an EvalCallback (BC, DAgger): no figure
            fig, ax = plt.subplots(figsize=(7, 4.2))
            quantity = "success rate"
            for (policy, e, t), c in curves.items():
                if (e, t) != (env, tier) or c is None:
                    continue
                quantity = "success rate" if c["quantity"] == "successes" else "mean return"
                line, = ax.plot(c["timesteps"], c["mean"], label=policy)
                ax.fill_between(c["timesteps"], c["lo"], c["hi"], alpha=0.2, color=line.get_color())
            ax.set_xlabel("env steps")
            ax.set_ylabel(f"EvalCallback {quantity}")
            ax.set_title(f"{env} ({tier})", fontsize=10)
            ax.legend(fontsize=8)
            name = f"learning_curves_{_suffix(env, tier)}.png"
            atomic_write_bytes(out / name, figure_png(fig, header, dpi=110))
            names.append(name)
    return names


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    from agents.sweep import add_address_argument

    parser.add_argument("--algos", default=",".join(POLICIES), help=f"comma list of {', '.join(POLICIES)}")
    parser.add_argument("--envs", default=",".join(ENVS), help="comma list of env ids")
    parser.add_argument("--tiers", default=DEFAULT_TIER,
                        help="comma list of scenarios each env is trained and evaluated on "
                             f"(default {DEFAULT_TIER})")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 per policy, env and tier")
    parser.add_argument("--timesteps", type=int, default=0, help="env steps per run (0: YAML n_timesteps)")
    parser.add_argument("--eval-episodes", type=int, default=500, help="held-out episodes per model")
    parser.add_argument("--eval-freq", type=int, default=20_000, help="EvalCallback period (env steps)")
    parser.add_argument("--callback-episodes", type=int, default=8, help="EvalCallback episodes")
    parser.add_argument("--save-freq", type=int, default=50_000, help="checkpoint period (env steps)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="at most this many trials at once (default: one per CPU of the cluster)")
    add_address_argument(parser)
    parser.add_argument("--conf-file", default=None,
                        help="hyperparameter YAML for every RL policy instead of the packaged "
                             "configs/hyperparams/<algo>.yml (recorded in the report; finished "
                             "runs must have been trained with it)")
    parser.add_argument("--out", default="results", help="where benchmark.json/.md and models/ go")
    parser.add_argument("--report-only", action="store_true",
                        help="write the report from the finished runs in --runs-dir (trained by "
                             "'findpath train' into <runs-dir>/<policy>/<env>/<tier>/seed<k>, or "
                             "copied from a cluster) without starting Ray")
    parser.add_argument("--local", action="store_true",
                        help="train the missing runs one after another in this process, without "
                             "Ray (a rerun continues; seeds, policies and tiers can be added "
                             "later), then report")
    parser.add_argument("--no-progress-bar", action="store_true", help="--local: no progress bar")
    parser.add_argument("--runs-dir", default=None,
                        help="the sweep: Tune experiment and runs (default <out>/../runs/benchmark); "
                             "on a multi-node cluster a directory every node mounts")


def check_arguments(args: argparse.Namespace) -> None:
    """Every flag checked before anything is started or written (lists parsed in place)."""
    from agents.train import check_values, resolve_config
    from agents.envs import check_env_id, check_scenario

    args.algos = _split(args.algos, POLICIES, "policy")
    args.envs = [e.strip() for e in args.envs.split(",") if e.strip()]
    args.tiers = [resolve_tier(t.strip()) for t in args.tiers.split(",") if t.strip()]
    if not args.envs or not args.tiers:
        raise UserError("--envs and --tiers need at least one entry each")
    for env in args.envs:
        check_env_id(env)
        for tier in args.tiers:
            check_scenario(env, tier)
    for flag, value, minimum in (("--seeds", args.seeds, 1), ("--eval-episodes", args.eval_episodes, 1),
                                 ("--timesteps", args.timesteps, 0), ("--eval-freq", args.eval_freq, 1),
                                 ("--callback-episodes", args.callback_episodes, 1),
                                 ("--save-freq", args.save_freq, 1)):
        at_least(value, minimum, flag)
    if args.jobs is not None:
        at_least(args.jobs, 1, "--jobs")
    if args.conf_file:
        args.conf_file = str(Path(args.conf_file).resolve())  # trials run in other directories
    for policy in args.algos:
        for env in args.envs:
            run = Run(policy, env, DEFAULT_TIER, 0)
            if run.imitation:
                from agents.imitation import check_block

                check_block(resolve_config("bc", env, False, None, {}))
            else:
                check_values(resolve_config(run.algo, env, run.residual, args.conf_file, {}))


def run(args: argparse.Namespace) -> int:
    from agents.sweep import claim_sweep_dir, ray_session, require_sweep, restorable_experiment
    from findpath_env.records import atomic_write, provenance

    if args.local and (args.report_only or args.address):
        raise UserError("--local trains here without Ray: not with --report-only or --address")
    if not (args.report_only or args.local):
        require_sweep("benchmark")
    check_arguments(args)
    out = output_dir(args.out)
    runs = Path(args.runs_dir) if args.runs_dir else out.parent / "runs" / "benchmark"
    output_dir(runs, "--runs-dir", create=False)
    runs_list = [Run(p, e, t, s) for e in args.envs for t in args.tiers for p in args.algos
                 for s in range(args.seeds)]
    start = time.perf_counter()
    if args.report_only:
        missing = [str(r.dir(runs)) for r in runs_list if not (r.dir(runs) / "final_model.zip").exists()]
        if missing:
            raise UserError(f"--report-only: {len(missing)} run(s) not finished (no final_model.zip): "
                            f"{', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}")
        for r in runs_list:
            check_hyperparameters(r, r.dir(runs), args.conf_file)
        output_dir(out / "models")
        trials: list[dict[str, Any]] = []
    elif args.local:
        output_dir(out / "models")
        trials = run_locally(runs_list, runs, args)
    else:
        resuming = claim_sweep_dir(runs, "benchmark", sweep_spec(args), "--runs-dir")
        restorable = restorable_experiment(runs / "tune", resuming)
        output_dir(out / "models")
        with ray_session(args.address):
            results = run_sweep(args, runs, restorable)
        trials = gather(results, runs)
    rows, curves = report_rows(runs_list, runs, out, args)
    command = "findpath benchmark " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    header = provenance(command)
    budget = {"timesteps": args.timesteps, "seeds": args.seeds, "tiers": args.tiers,
              "eval_episodes": args.eval_episodes, "heldout_seed": HELDOUT_SEED,
              "trials": len(trials), "wall_time_s": time.perf_counter() - start,
              "conf_file": conf_file_label(args.conf_file)}
    pngs = plot_curves(curves, out, args.envs, args.tiers, header)
    atomic_write(out / "benchmark.json", json.dumps(
        {"provenance": header, "budget": budget, "rows": rows,
         "learning_curves": {f"{p}/{e}/{t}": c for (p, e, t), c in curves.items()},
         "trials": trials, "tune_experiment": str(runs / "tune")}, indent=1))
    write_markdown(rows, out, header, budget, pngs)
    print(f"benchmark: {len(trials)} trials, {len(rows)} rows -> {out / 'benchmark.json'}, "
          f"{out / 'benchmark.md'}")
    write_aggregate_report(out, command)
    return 0


def run_locally(runs_list: list[Run], runs: Path, args: argparse.Namespace) -> list[dict[str, Any]]:
    """Every run of ``runs_list`` through :func:`run_trial` in this process, in order (finished
    ones only checked and evaluated): the trials' records for ``benchmark.json``."""
    from tqdm.auto import tqdm

    from agents.train import one_thread

    # torch and numba on one thread each, as in a Tune trial; numba's by call, not by
    # NUMBA_NUM_THREADS (numba refuses a changed variable once its thread pool runs)
    one_thread()
    spec = {"timesteps": args.timesteps, "eval_freq": args.eval_freq,
            "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
            "conf_file": args.conf_file, "eval_episodes": args.eval_episodes}
    for run in runs_list:  # every setting checked before the first (long) run starts
        if (run.dir(runs) / "final_model.zip").exists():
            check_settings(run, run.dir(runs), spec)
    records = []
    bar = tqdm(runs_list, desc="benchmark runs", unit="run", disable=args.no_progress_bar)
    for run in bar:
        bar.set_postfix_str(f"{run.policy} {run.env} {run.tier} seed {run.seed}")
        run_dir = output_dir(run.dir(runs), "--runs-dir")
        start = time.perf_counter()
        summary = run_trial({**spec, "policy": run.policy, "env": run.env, "tier": run.tier,
                             "seed": run.seed}, run_dir)
        _drop_resume_state(run_dir)
        records.append({"policy": run.policy, "env": run.env, "tier": run.tier, "seed": run.seed,
                        "run_dir": str(run_dir), "result": {
                            **{f"heldout_{m}": summary[m] for m in MODEL_METRICS},
                            "wall_time_s": time.perf_counter() - start}})
    return records


def write_aggregate_report(out: Path, command: str) -> None:
    """``aggregate.json``/``.md``/``.png`` of ``out / "benchmark.json"`` next to it
    (:mod:`agents.aggregate`, rliable); without rliable (the 'sweep' extra) a note says how to
    get them."""
    from agents.aggregate import missing_dependency, read_benchmark, write_aggregate

    missing = missing_dependency()
    if missing:
        print(f"benchmark: no aggregate.* ({missing} is missing: pip install 'findpath[sweep]')")
        return

    path = out / "benchmark.json"  # aggregated as the file holds it, as the standalone entry does
    write_aggregate(read_benchmark(json.loads(path.read_text()), str(path)), out, command)
    print(f"benchmark: rliable aggregate -> {out / 'aggregate.json'}, {out / 'aggregate.md'}, "
          f"{out / 'aggregate.png'}")
