"""One trial of the benchmark: train (or continue) a run into its directory with ``findpath
train``'s code, then evaluate its model on the held-out episodes; :func:`benchmark_trial` is the
same as a Ray Tune function trainable (reports, checkpoints, restore).
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

from agents import imitation
from agents.commands.train import train_namespace
from agents.sweeps.benchmark.heldout import HELDOUT_SEED, MODEL_METRICS, evaluated
from agents.sweeps.benchmark.runs import Run, model_file, tier_slug
from agents.sweeps.benchmark.settings import check_settings
from agents.sweeps.ray_session import limit_threads
from agents.training.configure import build_config, read_config, write_config
from agents.training.loop import train
from findpath_env.records import atomic_write


#: a finished trial's record in its final checkpoint (re-reported as it is if restored)
DONE_NAME = "done.json"


def run_trial(spec: dict[str, Any], run_dir: Path,
              on_checkpoint: Callable[[int], None] | None = None,
              on_evaluation: Callable[[int, float, float], None] | None = None) -> dict[str, Any]:
    """Train (or continue from ``run_dir``'s checkpoint) the run ``spec`` describes (keys
    ``policy env tier seed timesteps eval_freq callback_episodes save_freq conf_file
    eval_episodes``) into ``run_dir``, then evaluate its best model on the held-out episodes.
    The held-out summary. What a Tune trial runs; the same without Ray gives the same numbers."""
    run = Run(spec["policy"], spec["env"], spec["tier"], int(spec["seed"]))
    if (run_dir / "final_model.zip").exists():
        check_settings(run, run_dir, spec)
    elif run.imitation and not (run_dir / "checkpoint.json").exists():
        imitation.run(train_namespace(
            algo=run.algo, env=run.env, scenario=run.tier, seed=run.seed, out=str(run_dir),
            timesteps=(spec["timesteps"] or None) if run.steps_sized else None,
            eval_freq=spec["eval_freq"], eval_episodes=spec["callback_episodes"],
            save_freq=spec["save_freq"], env_kwargs=dict(spec.get("env_kwargs") or {}),
            no_progress_bar=True))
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
                env_kwargs=dict(spec.get("env_kwargs") or {}), no_progress_bar=True)).replace(
                command=f"findpath benchmark trial {run.policy} {run.env} {run.tier} seed {run.seed}")
            write_config(config, run_dir)
        train(config, run_dir, resume=resume, progress_bar=False, on_checkpoint=on_checkpoint,
              on_evaluation=on_evaluation)
    summary, _ = evaluated(run_dir, str(model_file(run_dir)), run.env, run.tier,
                           spec["eval_episodes"], HELDOUT_SEED, spec.get("env_kwargs"))
    return summary


def drop_resume_state(run_dir: Path) -> None:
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
        drop_resume_state(run_dir)
        final = {**latest, **{f"heldout_{m}": summary[m] for m in MODEL_METRICS},
                 "finished": 1, "finished_at": time.time(),
                 "resumed_from_timesteps": resumed_from}
        atomic_write(done, json.dumps(final))
        tune.report(final, checkpoint=tune.Checkpoint.from_directory(str(run_dir)))


def trial_dirname(trial) -> str:
    """Tune trial directory name: ``<policy>_<env>_<tier>_seed<k>_<trial id>``."""
    c = trial.config
    return f"{c['policy']}_{c['env']}_{tier_slug(c['tier'])}_seed{c['seed']}_{trial.trial_id}"
