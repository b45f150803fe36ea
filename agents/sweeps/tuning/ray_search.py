"""``findpath tune`` on Ray Tune: ``ray.tune.search.optuna.OptunaSearch`` (TPE, seeded) and Tune's
``ASHAScheduler``, on a local Ray or ``--address`` (:mod:`agents.sweeps.ray_session`); resumes
when rerun.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from agents.sweeps.ray_session import fit_or_restore, progress_reporter
from agents.sweeps.tuning.results import record
from agents.sweeps.tuning.space import define_space
from agents.sweeps.tuning.trial import METRIC, REDUCTION_FACTOR, final_steps, ray_trial


def trial_dirname(trial) -> str:
    """Tune trial directory name ``trial<NNNN>_<id>``: NNNN is Tune's 1-based trial counter
    (its ``experiment_tag`` starts with it), the order OptunaSearch sampled them in."""
    return f"trial{int(trial.experiment_tag.split('_')[0]):04d}_{trial.trial_id}"


def trial_number(result) -> int:
    """The 0-based number of a trial (its directory, :func:`trial_dirname`)."""
    return int(Path(result.path).name[len("trial"):len("trial") + 4]) - 1


def tune_with_ray(settings: dict[str, Any], out: Path, restorable: bool, trials: int,
                  jobs: int | None, columns: list[str]) -> list[dict[str, Any]]:
    """All trials through Ray Tune (OptunaSearch + ASHA); their records."""
    import optuna
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    trainable = tune.with_resources(tune.with_parameters(ray_trial, settings=settings), {"cpu": 1})

    def make_tuner():
        space = functools.partial(define_space, algo=settings["algo"],
                                  n_actions=settings["n_actions"], n_envs=settings["n_envs"])
        # metric and mode given to both: a define-by-run OptunaSearch ignores TuneConfig's
        searcher = OptunaSearch(space=space, metric=METRIC, mode="max",
                                sampler=optuna.samplers.TPESampler(seed=settings["seed"]))
        scheduler = ASHAScheduler(time_attr="timesteps", metric=METRIC, mode="max",
                                  max_t=final_steps(settings), grace_period=settings["eval_freq"],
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
    for r in sorted(results, key=trial_number):
        latest = r.metrics or {}
        if r.error is not None:
            state = "FAIL"
        elif (latest.get("timesteps") or 0) < final_steps(settings):
            state = "PRUNED"
        else:
            state = "COMPLETE"
        records.append(record(trial_number(r), state, dict(r.config), latest))
    return records
