"""The callbacks of a training run: the EvalCallback that keeps the log and the best model by
:func:`agents.training.selection.best_evaluation`'s order, periodic checkpoints, and the
critic warm-up of residual and warm-started runs.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.model_io import save_model
from agents.residual import CriticWarmup
from agents.run_config import RunConfig
from agents.training.checkpoints import model_meta, save_checkpoint
from agents.training.selection import best_evaluation, evaluation_key
from findpath_env.records import atomic_path


class RunEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` for a run directory ``out``: the log ``out/evaluations.npz``
    (timesteps, results, ep_lengths, successes) is replaced atomically after every
    evaluation, an earlier log is continued (resume), ``save_best(model)`` is called when an
    evaluation is the best so far by :func:`agents.training.selection.best_evaluation`'s order
    (success rate, then mean reward), and ``on_evaluation(timesteps, success_rate, mean_reward)`` after each one.

    SB3 writes its log itself with ``np.savez`` on every evaluation; it writes into the
    scratch folder ``out/.evaluations/`` (``log_path``), and this class copies it into place
    through :func:`findpath_env.records.atomic_path`, so a kill mid-write leaves the last
    complete log. SB3's own best-model saving (by mean reward alone) is not used."""

    def __init__(self, out: Path, eval_env,
                 on_evaluation: Callable[[int, float, float], None] | None = None,
                 save_best: Callable[[Any], None] | None = None, **kwargs):
        super().__init__(eval_env, log_path=str(out / ".evaluations"),
                         best_model_save_path=None, **kwargs)
        self.log_file = out / "evaluations.npz"
        self.on_evaluation = on_evaluation
        self.save_best = save_best
        self.best_key = (-np.inf, -np.inf)
        if self.log_file.exists():  # resume: continue the earlier log and its best
            with np.load(self.log_file) as data:
                self.evaluations_timesteps = list(data["timesteps"])
                self.evaluations_results = [list(r) for r in data["results"]]
                self.evaluations_length = [list(r) for r in data["ep_lengths"]]
                if "successes" in data:
                    self.evaluations_successes = [list(r) for r in data["successes"]]
                best = best_evaluation(data)
                if best is not None:
                    self.best_key = best[1]

    def _on_step(self) -> bool:
        n_evaluations = len(self.evaluations_timesteps)
        continue_training = super()._on_step()
        if len(self.evaluations_timesteps) > n_evaluations:  # it evaluated in this step
            with atomic_path(self.log_file) as tmp:
                shutil.copyfile(f"{self.log_path}.npz", tmp)
            successes = self.evaluations_successes
            rate = float(np.mean(successes[-1])) if successes else float("nan")
            key = evaluation_key(rate, float(self.last_mean_reward))
            if key > self.best_key:
                self.best_key = key
                if self.save_best is not None:
                    self.save_best(self.model)
            if self.on_evaluation is not None:
                self.on_evaluation(int(self.num_timesteps), rate, float(self.last_mean_reward))
        return continue_training


class RunCheckpoint(BaseCallback):
    """Every ``save_freq`` env steps of ``config``'s run in ``out``: model, replay buffer,
    VecNormalize, then the pointer (:func:`agents.training.checkpoints.save_checkpoint`);
    ``on_checkpoint(timesteps)`` after each."""

    def __init__(self, out: Path, config: RunConfig, vecnorm,
                 on_checkpoint: Callable[[int], None] | None = None, n_envs: int | None = None):
        super().__init__()
        self.out, self.config, self.vecnorm = out, config, vecnorm
        self.on_checkpoint = on_checkpoint
        self.every = max(config.save_freq // (n_envs or config.n_envs), 1)

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            save_checkpoint(self.model, self.out, self.config, self.vecnorm)
            if self.on_checkpoint is not None:
                self.on_checkpoint(int(self.model.num_timesteps))
        return True


def make_callbacks(config: RunConfig, out: Path, vecnorm, eval_env,
                   on_checkpoint: Callable[[int], None] | None = None,
                   on_evaluation: Callable[[int, float, float], None] | None = None,
                   n_envs: int | None = None):
    """The callbacks of ``config``'s run in ``out``: the :class:`RunEvalCallback` on
    ``eval_env``, the :class:`RunCheckpoint`, and the critic warm-up of a residual or
    warm-started run with ``critic_warmup`` > 0. ``n_envs``: the training VecEnv's rows
    (default the config's ``n_envs``; a shared-policy run has one row per object), which turn
    the periods in env steps into calls."""
    n_envs = n_envs or config.n_envs
    evaluator = RunEvalCallback(
        out, eval_env, on_evaluation, n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // n_envs, 1), deterministic=True, verbose=0,
        save_best=lambda model: save_model(model, out / "best_model.zip", model_meta(config),
                                           vecnorm))
    callbacks = [evaluator, RunCheckpoint(out, config, vecnorm, on_checkpoint, n_envs)]
    warmup = int(config.hyperparams.get("critic_warmup", 0) or 0)
    if (config.residual or config.warm_start) and warmup > 0:
        callbacks.append(CriticWarmup(warmup))
    return callbacks
