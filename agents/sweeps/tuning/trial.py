"""One trial of ``findpath tune``: a sampled block trained for the budget in a scratch
directory through the zoo YAML it would be written as; :func:`ray_trial` is the same as a Ray
Tune function trainable. What the pruners see of it: :data:`METRIC` after each evaluation.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any, Callable

import yaml

from agents.commands.train import train_namespace
from agents.sweeps.ray_session import limit_threads
from agents.sweeps.tuning.space import trial_block
from agents.training.configure import build_config, write_config
from agents.training.loop import train


#: successive halving keeps the best 1/REDUCTION_FACTOR of the trials at each rung
REDUCTION_FACTOR = 3
#: metric names of the intermediate results
METRIC = "success_rate"


def final_steps(settings: dict[str, Any]) -> int:
    return settings["eval_freq"] * settings["n_evaluations"]


def run_tune_trial(settings: dict[str, Any], block: dict[str, Any],
                   on_evaluation: Callable[[int, float, float], None]) -> None:
    """Train one trial's ``block`` for ``settings['budget']`` steps in a scratch directory,
    through the zoo YAML it would be written as (what is trained is what is written)."""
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

    limit_threads()
    block = trial_block(settings, optuna.trial.FixedTrial(params))

    def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
        tune.report({"timesteps": timesteps, METRIC: success_rate, "mean_reward": mean_reward})

    run_tune_trial(settings, block, on_evaluation)
