"""``train()``: one run, fresh or resumed from its folder's last checkpoint, on one torch and
one numba thread.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

import numba
import torch as th
from stable_baselines3.common.vec_env import VecNormalize

from agents.model_io import algo_class, load_model, load_replay_buffer, load_vecnormalize, save_model
from agents.residual import zero_init_actor
from agents.run_config import RunConfig
from agents.training.callbacks import make_callbacks
from agents.training.checkpoints import model_meta, record_wall_time
from agents.training.sb3_env import make_sb3_env
from agents.training.sb3_kwargs import algo_kwargs
from agents.training.warm_start import freeze_observation_statistics, init_policy_path, warm_start
from agents.user_input import UserError

#: seeds: training sub-envs use seed + i; the EvalCallback's env uses this offset + seed
EVAL_CALLBACK_SEED_OFFSET = 1_000_000


def one_thread() -> None:
    """One torch thread and one numba thread: torch with two threads is erratic on this CPU,
    and the native vector env's parallel kernel gains nothing on a handful of rows but stalls
    whenever another process holds the second core (parallel sweeps run one run per core)."""
    th.set_num_threads(1)
    numba.set_num_threads(1)


def train(config: RunConfig, out: Path, resume: bool = False, progress_bar: bool = True,
          trust_pickle: bool = False,
          on_checkpoint: Callable[[int], None] | None = None,
          on_evaluation: Callable[[int, float, float], None] | None = None):
    """Train (or continue) the run ``config`` into ``out``; returns the model. ``trust_pickle``
    lets a resume read a checkpoint of an older findpath, which kept pickles.

    ``on_checkpoint(timesteps)`` is called after each complete checkpoint and
    ``on_evaluation(timesteps, success_rate, mean_reward)`` after each EvalCallback evaluation
    (the sweeps report to Ray Tune / Optuna through them)."""
    one_thread()
    algo, block = config.algo, config.hyperparams
    env = make_sb3_env(config, config.n_envs, config.seed)
    eval_env = make_sb3_env(config, min(config.eval_episodes, 8),
                            EVAL_CALLBACK_SEED_OFFSET + config.seed, training=False)
    pointer = out / "checkpoint.json"
    if resume:  # weights, JSON and arrays only: nothing in the run folder is un-pickled
        entry = json.loads(pointer.read_text())
        pickled = [k for k in ("vecnormalize", "replay_buffer")
                   if k in entry and not entry[k].endswith(".npz")]
        if pickled and not trust_pickle:
            raise UserError(f"cannot resume {str(out)!r}: its checkpoint keeps the "
                            f"{' and '.join(pickled)} as pickles (a run of an older findpath); "
                            "pass --trust-pickle if the run is your own, or start it again")
        if "vecnormalize" in entry:
            env = VecNormalize.load(str(out / entry["vecnormalize"]), env.venv) \
                if "vecnormalize" in pickled else load_vecnormalize(out / entry["vecnormalize"], env.venv)
        # the training settings the model's JSON cannot carry come from the run's own config
        settings = algo_kwargs(algo, block, env.action_space.shape[0])
        model, _ = load_model(out / entry["model"], device=config.device, env=env,
                              settings=settings, trust_pickle=trust_pickle,
                              tensorboard_log=str(out / "tb"))
        if "replay_buffer" in pickled:
            model.load_replay_buffer(str(out / entry["replay_buffer"]))
        elif "replay_buffer" in entry:
            load_replay_buffer(model.replay_buffer, out / entry["replay_buffer"])
    else:
        kwargs = algo_kwargs(algo, block, env.action_space.shape[0])
        try:
            model = algo_class(algo)(env=env, seed=config.seed, device=config.device,
                                tensorboard_log=str(out / "tb"), verbose=0, **kwargs)
        except (TypeError, ValueError, AssertionError, KeyError) as exc:
            raise UserError(f"bad hyperparameters for {algo}: {exc}".splitlines()[0]) from None
        if config.residual:
            zero_init_actor(model)
        if config.hyperparams.get("init_policy") is not None:  # a curriculum's next stage
            warm_start(model, env, {"model": str(init_policy_path(
                config.hyperparams["init_policy"], config.seed)), "log_std": None})
        if config.warm_start:
            warm_start(model, env, config.warm_start)
    if config.warm_start and isinstance(env, VecNormalize):
        freeze_observation_statistics(env)  # also after a resume: the checkpoint's are BC's
    vecnorm = env if isinstance(env, VecNormalize) else None
    remaining = config.n_timesteps - model.num_timesteps
    if remaining > 0:
        start = time.perf_counter()
        model.learn(remaining, callback=make_callbacks(config, out, vecnorm, eval_env, on_checkpoint,
                                                       on_evaluation, n_envs=env.num_envs),
                    reset_num_timesteps=not resume, tb_log_name="run", progress_bar=progress_bar)
        record_wall_time(out, time.perf_counter() - start)
    save_model(model, out / "final_model.zip", model_meta(config), vecnorm)
    if not (out / "best_model.zip").exists():
        save_model(model, out / "best_model.zip", model_meta(config), vecnorm)
    env.close()
    eval_env.close()
    return model
