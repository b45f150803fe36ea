"""The benchmark on Ray Tune: every (policy, env, tier, seed) as one trial of a grid (fresh or
restored), then each finished trial's final checkpoint gathered into its run directory.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path
from typing import Any

from agents.sweeps.benchmark.runs import Run
from agents.sweeps.benchmark.trial import benchmark_trial, trial_dirname
from agents.sweeps.ray_session import fit_or_restore, progress_reporter
from agents.user_input import UserError
from findpath_env.records import atomic_write


#: the file of a gathered run naming the Tune checkpoint it was copied from
SOURCE_NAME = "tune_checkpoint.txt"


def sweep_spec(args: argparse.Namespace) -> dict[str, Any]:
    """What identifies a sweep (its marker): changing any of it needs another ``--runs-dir``.
    ``--eval-episodes`` is not in it: a changed count is evaluated afresh by the driver."""
    return {"policies": args.algos, "envs": args.envs, "tiers": args.tiers, "seeds": args.seeds,
            "timesteps": args.timesteps, "eval_freq": args.eval_freq,
            "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
            "conf_file": args.conf_file,
            **({"env_kwargs": args.env_kwargs} if getattr(args, "env_kwargs", None) else {})}


def run_sweep(args: argparse.Namespace, runs: Path, restorable: bool) -> list[Any]:
    """All trials through Ray Tune (fresh or resumed); the finished trials' ``Result``s.
    A :class:`UserError` listing the trials that failed or were interrupted."""
    from ray import tune

    trainable = tune.with_resources(benchmark_trial, {"cpu": 1})
    settings = {"timesteps": args.timesteps, "eval_freq": args.eval_freq,
                "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
                "conf_file": args.conf_file, "eval_episodes": args.eval_episodes,
                "env_kwargs": getattr(args, "env_kwargs", None) or {}}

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
                # two: a driver killed within EXPERIMENT_STATE_PERIOD_S of a trial checkpoint
                # leaves a snapshot naming the previous one, which one kept would have deleted
                checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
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
