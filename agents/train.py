"""Training an SB3 agent on a findpath env, rl-baselines3-zoo style: what ``findpath train`` runs
(its arguments and the dispatch to :mod:`agents.imitation` are :mod:`agents.train_command`).

    findpath train --algo sac --env FindPath2Arm-v0 -n 20000 --seed 0 --out runs/sac_arm
    findpath train --algo td3 --env FindPath2Arm-v0 --residual --out runs/rtd3_arm
    findpath train --resume --out runs/sac_arm            # continue a killed run
    findpath train --algo dagger --env FindPath2Point-v0 --demos DIR --out runs/dagger

``--algo bc``, ``dagger`` and ``bc-ppo`` learn from the expert's demonstrations
(:mod:`agents.imitation`, hyperparameters in ``configs/hyperparams/bc.yml``).

Hyperparameters come from ``configs/hyperparams/<algo>.yml`` (or ``--conf-file``), keyed by env
id, with zoo keys (``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` as a
string, ``noise_type``/``noise_std``, ``lin_<x>`` learning-rate schedules, ``env_kwargs``): the
same file runs unchanged under ``python -m rl_zoo3.train --conf-file``. findpath's own keys
(``residual_scale``, ``critic_warmup``) live under the top-level key ``residual:``, keyed by env
id again, and override the env's block under ``--residual`` (zoo reads only the block of its
``--env``, so it never sees them); ``--hyperparams k=v`` overrides last.

Output directory::

    config.yml              the resolved configuration (what --resume reads)
    checkpoint.json         pointer to the last complete checkpoint (written last, atomically)
    checkpoints/            model, replay buffer (off-policy) and VecNormalize statistics of
                            that checkpoint (the last two as plain .npz arrays, no pickles)
    best_model.zip          the EvalCallback's best evaluation: highest success rate, ties
                            broken by mean reward (not SB3's best mean reward: a shaped return
                            can prefer a checkpoint that succeeds less)
    final_model.zip         at the end of training
    evaluations.npz         EvalCallback log: timesteps, results, ep_lengths, successes
    tb/                     TensorBoard logs

Models are self-describing zips (:mod:`agents.model_io`): ``findpath eval --policy x.zip``.
Training runs on the env's native vector env through :class:`agents.vec_adapter.GymnasiumVecEnv`,
with one torch and one numba thread per process (:func:`one_thread`).

Resume: a checkpoint is complete once ``checkpoint.json`` points at it (files are written first,
each atomically). ``--resume`` reloads model, optimiser state (weights and JSON only, nothing
un-pickled: :mod:`agents.safe_load`), VecNormalize statistics and the
off-policy replay buffer, continues ``num_timesteps``, the TensorBoard run and the EvalCallback
log. SB3 calls callbacks before it stores a step's transition, so the replay buffer of a resumed
run lacks the one transition per sub-env of the step the checkpoint was taken at.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import math
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import yaml

from agents.user_input import UserError, at_least, parse_key_values
from agents.run_config import RunConfig
from agents.model_io import (
    algo_class, load_model, load_replay_buffer, load_vecnormalize, save_model,
    save_replay_buffer, save_vecnormalize,
)
from findpath_env.records import atomic_path

#: learning from the expert (agents/imitation.py); their models are PPO zips
IMITATION_ALGOS = ("bc", "dagger", "bc-ppo")
#: keys of a hyperparameter block that are not arguments of the algorithm's constructor
SPECIAL_KEYS = ("n_timesteps", "n_envs", "normalize", "noise_type", "noise_std", "env_kwargs",
                "residual_scale", "critic_warmup")
#: top-level key of a hyperparameter file: ``{env id: overrides}`` under ``--residual``. Not an
#: env id, so rl-baselines3-zoo (which reads only the block of its ``--env``) never sees it
RESIDUAL_KEY = "residual"
DEFAULT_RESIDUAL_SCALE = 0.3
#: seeds: training sub-envs use seed + i; the EvalCallback's env uses this offset + seed
EVAL_CALLBACK_SEED_OFFSET = 1_000_000


# ---------------------------------------------------------------------- configuration
def hyperparams_path(algo: str) -> Path:
    from findpath_env.scenario import config_dir

    return config_dir() / "hyperparams" / f"{algo}.yml"


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``--hyperparams k=v ...`` as a dict, each value parsed as YAML (``1e-3``, ``true``, ``[64, 64]``)."""
    return parse_key_values(items, "--hyperparams")


def resolve_config(algo: str, env_id: str, residual: bool, conf_file: str | None,
                   overrides: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameter block for ``algo`` on ``env_id`` (residual block and overrides applied)."""
    from findpath_env.scenario import load_yaml

    path = Path(conf_file) if conf_file else hyperparams_path(algo)
    table = load_yaml(path, "hyperparameter file") or {}
    if not isinstance(table, dict):
        raise UserError(f"hyperparameter file {str(path)!r} must map env ids to settings")
    if env_id not in table:
        raise UserError(f"hyperparameter file {str(path)!r} has no entry for {env_id!r} "
                        f"(has {sorted(table)})")
    block = dict(table[env_id])
    if "residual" in block:
        raise UserError(f"hyperparameter file {str(path)!r}: the residual overrides of {env_id} "
                        f"belong under the top-level key 'residual:' (residual: {{{env_id}: ...}}), "
                        "not inside the env's block, which rl-baselines3-zoo passes to the algorithm")
    if residual:
        extra = table.get(RESIDUAL_KEY) or {}
        if not isinstance(extra, dict) or not isinstance(extra.get(env_id) or {}, dict):
            raise UserError(f"hyperparameter file {str(path)!r}: '{RESIDUAL_KEY}:' must map env "
                            "ids to settings")
        block.update(extra.get(env_id) or {})
    block.update(overrides)
    return block


def _schedule(value):
    """Zoo's ``lin_<x>``: linear decay from ``x`` to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            start = float(value[4:])
        except ValueError:
            raise UserError(f"schedule {value!r} must be lin_<number>") from None
        return lambda progress: progress * start
    return value


#: the torch classes a zoo ``policy_kwargs`` string may name, as ``nn.X``, ``th.nn.X`` or
#: ``torch.nn.X`` (activations) and ``th.optim.X`` / ``torch.optim.X`` (optimisers)
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Mish", "Sigmoid", "Softplus",
               "SELU", "Identity")
OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")


def _torch_name(dotted: str):
    """The torch class a whitelisted dotted name means, or None."""
    for prefix in ("nn.", "th.nn.", "torch.nn."):
        if dotted.startswith(prefix) and dotted[len(prefix):] in ACTIVATIONS:
            import torch as th

            return getattr(th.nn, dotted[len(prefix):])
    for prefix in ("th.optim.", "torch.optim."):
        if dotted.startswith(prefix) and dotted[len(prefix):] in OPTIMIZERS:
            import torch as th

            return getattr(th.optim, dotted[len(prefix):])
    return None


def _literal(node: ast.AST):
    """The value of one node of a zoo kwargs string: literals (numbers, strings, booleans, None,
    lists, tuples, dicts), ``dict(key=value, ...)`` and the whitelisted torch names; a
    ``ValueError`` naming the first fragment that is anything else. Nothing is executed."""
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)) \
            and isinstance(node.operand, ast.Constant) and type(node.operand.value) in (int, float):
        return -node.operand.value if isinstance(node.op, ast.USub) else node.operand.value
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict) and None not in node.keys:
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" \
            and not node.args and all(k.arg is not None for k in node.keywords):
        return {k.arg: _literal(k.value) for k in node.keywords}
    if isinstance(node, (ast.Name, ast.Attribute)):
        found = _torch_name(ast.unparse(node))
        if found is not None:
            return found
        raise ValueError(f"unknown name {ast.unparse(node)!r} (allowed: nn.<activation>, "
                         f"th.nn.<activation> with <activation> one of {list(ACTIVATIONS)}, "
                         f"th.optim.<optimiser> one of {list(OPTIMIZERS)})")
    raise ValueError(f"{ast.unparse(node)!r} is not a literal, dict(...) or an allowed torch name")


def parse_policy_kwargs(value, key: str = "policy_kwargs") -> dict[str, Any]:
    """A block's ``policy_kwargs`` (or ``normalize``, named by ``key``) as a dict: a dict as is,
    zoo's string form (``"dict(net_arch=[64, 64], activation_fn=nn.ReLU)"``) parsed with
    :mod:`ast` into literals, ``dict(...)`` calls and whitelisted torch classes
    (:data:`ACTIVATIONS`, :data:`OPTIMIZERS`), never evaluated; a :class:`UserError` otherwise."""
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    try:
        out = _literal(ast.parse(str(value).strip(), mode="eval").body)
    except SyntaxError as exc:
        raise UserError(f"{key} {value!r} cannot be parsed: {exc.msg}") from None
    except ValueError as exc:
        raise UserError(f"{key} {value!r} cannot be parsed: {exc}") from None
    if not isinstance(out, dict):
        raise UserError(f"{key} must be a dict, got {value!r}")
    return out


#: ranges of common hyperparameters, checked before SB3 sees them (it would fail late or NaN)
RANGES: dict[str, tuple[float, float]] = {
    "gamma": (0.0, 1.0), "gae_lambda": (0.0, 1.0), "tau": (0.0, 1.0), "clip_range": (0.0, 10.0),
    "ent_coef": (0.0, 10.0), "vf_coef": (0.0, 100.0), "max_grad_norm": (0.0, 1e9),
    "noise_std": (0.0, 10.0), "residual_scale": (0.0, 10.0),
}
POSITIVE_INTS = ("n_steps", "batch_size", "n_epochs", "buffer_size", "gradient_steps",
                 "policy_delay", "n_envs", "n_timesteps")


def check_values(block: dict[str, Any]) -> None:
    """A :class:`UserError` naming the first out-of-range value of ``block``."""
    env_kwargs = block.get("env_kwargs")
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise UserError(f"hyperparameter env_kwargs must be a mapping of env options (e.g. "
                        f"{{num_objects: 3}}), got {env_kwargs!r}")
    for key, (lo, hi) in RANGES.items():
        v = block.get(key)
        if v is None or (key == "ent_coef" and isinstance(v, str)):
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise UserError(f"hyperparameter {key} must be a number in [{lo:g}, {hi:g}], got {v!r}")
    for key in POSITIVE_INTS:
        v = block.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < (1 if key != "gradient_steps" else -1) or v == 0):
            raise UserError(f"hyperparameter {key} must be a positive integer, got {v!r}")
    lr = block.get("learning_rate")
    if lr is not None and not (isinstance(lr, str) and lr.startswith("lin_")) and (
            isinstance(lr, bool) or not isinstance(lr, (int, float)) or not lr > 0):
        raise UserError(f"hyperparameter learning_rate must be a positive number or lin_<x>, "
                        f"got {lr!r}")


def algo_kwargs(algo: str, block: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """Constructor arguments of the SB3 class from a hyperparameter block; unknown keys and bad
    values are :class:`UserError`s naming them."""
    cls = algo_class(algo)
    check_values(block)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "env"}
    kwargs = {k: v for k, v in block.items() if k not in SPECIAL_KEYS}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise UserError(f"unknown hyperparameter(s) {unknown} for {algo}")
    kwargs.setdefault("policy", "MlpPolicy")
    kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs.get("policy_kwargs"))
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key])
    if block.get("noise_type"):
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        # the zoo's two noise types (rl_zoo3's TD3 sampler proposes both)
        noises = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if block["noise_type"] not in noises:
            raise UserError(f"noise_type must be one of {list(noises)}, got {block['noise_type']!r}")
        std = float(block.get("noise_std", 0.1))
        kwargs["action_noise"] = noises[block["noise_type"]](np.zeros(n_actions),
                                                             std * np.ones(n_actions))
    if "train_freq" in kwargs and isinstance(kwargs["train_freq"], list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    return kwargs


def updates_per_transition(algo: str, block: Mapping[str, Any], n_envs: int) -> float | None:
    """Gradient steps per collected transition of ``algo`` under the hyperparameter ``block``
    (SB3's defaults for keys it lacks): PPO and A2C ``n_epochs * ceil(n_steps n_envs / batch) /
    (n_steps n_envs)`` (A2C: one step per rollout), off-policy ``gradient_steps / (train_freq
    n_envs)`` (``gradient_steps = -1``: one per transition). None when it is not a fixed number
    (``train_freq`` counted in episodes)."""
    cls = algo_class(algo)
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()
                if p.default is not inspect.Parameter.empty}

    def get(key):
        return block.get(key, defaults.get(key))

    if "n_epochs" in defaults or algo == "a2c":
        rollout = int(get("n_steps")) * n_envs
        if algo == "a2c":
            return 1.0 / rollout
        minibatches = math.ceil(rollout / int(get("batch_size")))
        return int(get("n_epochs")) * minibatches / rollout
    freq = get("train_freq")
    if isinstance(freq, (list, tuple)):
        if str(freq[1]) != "step":
            return None
        freq = freq[0]
    steps = int(get("gradient_steps"))
    return 1.0 if steps < 0 else steps / (int(freq) * n_envs)


# ---------------------------------------------------------------------- environments
def env_options(config: RunConfig) -> dict[str, Any]:
    """Keyword arguments of ``gymnasium.make_vec`` for a resolved config: ``env_kwargs``, the
    scenario and the residual mode. The env's shaping is an undiscounted potential difference by
    default, whatever the agent's ``gamma`` (:mod:`findpath_env.envs.task`, "Why it cannot be
    gamed"), so nothing of the agent's discount is passed to the env."""
    from agents.envs import residual_env_kwargs

    kwargs = dict(config.hyperparams.get("env_kwargs") or {})
    if config.scenario:
        kwargs["scenario"] = config.scenario
    if config.residual:
        kwargs.update(residual_env_kwargs(
            config.hyperparams.get("residual_scale", DEFAULT_RESIDUAL_SCALE)))
    return kwargs


def _normalize_kwargs(value) -> dict[str, Any] | None:
    if not value:
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        return parse_policy_kwargs(value, "normalize")
    return dict(value)


def make_sb3_env(config: RunConfig, n_envs: int, seed: int, training: bool = True):
    """SB3 VecEnv over the native vector env: monitored (SB3 logs ``is_success``) and, if configured,
    ``VecNormalize`` (not updated and reward not normalised when ``training`` is False)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.vec_adapter import GymnasiumVecEnv, make_vector

    venv = VecMonitor(GymnasiumVecEnv(make_vector(config.env, n_envs, **env_options(config))))
    venv.seed(seed)
    norm = _normalize_kwargs(config.hyperparams.get("normalize"))
    if norm is not None:
        if not training:
            norm = {**norm, "norm_reward": False}
        venv = VecNormalize(venv, training=training, **norm)
    return venv


# ---------------------------------------------------------------------- callbacks
def model_meta(config: RunConfig) -> dict[str, Any]:
    """The ``findpath.json`` of a model trained with ``config`` (:mod:`agents.model_io`)."""
    meta = {"algo": config.algo, "env": config.env, "scenario": config.scenario,
            "residual": config.residual, "env_options": env_options(config),
            "seed": config.seed}
    if config.warm_start:  # bc-ppo: the BC model PPO started from
        meta["warm_start"] = dict(config.warm_start)
    return meta


def _callbacks(config: RunConfig, out: Path, vecnorm, eval_env,
               on_checkpoint: Callable[[int], None] | None = None,
               on_evaluation: Callable[[int, float, float], None] | None = None):
    from stable_baselines3.common.callbacks import BaseCallback

    from agents.residual import CriticWarmup

    n_envs = config.n_envs

    class Checkpoint(BaseCallback):
        """Every ``save_freq`` steps: model, replay buffer, VecNormalize, then the pointer."""

        def __init__(self, save_freq: int):
            super().__init__()
            self.every = max(save_freq // n_envs, 1)

        def _on_step(self) -> bool:
            if self.n_calls % self.every == 0:
                save_checkpoint(self.model, out, config, vecnorm)
                if on_checkpoint is not None:
                    on_checkpoint(int(self.model.num_timesteps))
            return True

    evaluator = _eval_callback_class()(
        out, eval_env, on_evaluation, n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // n_envs, 1), deterministic=True, verbose=0,
        save_best=lambda model: save_model(model, out / "best_model.zip", model_meta(config),
                                           vecnorm))
    callbacks = [evaluator, Checkpoint(config.save_freq)]
    warmup = int(config.hyperparams.get("critic_warmup", 0) or 0)
    if (config.residual or config.warm_start) and warmup > 0:
        callbacks.append(CriticWarmup(warmup))
    return callbacks


def _eval_callback_class():
    """:class:`RunEvalCallback`, defined on first use (SB3 is imported only for training)."""
    from stable_baselines3.common.callbacks import EvalCallback

    class RunEvalCallback(EvalCallback):
        """SB3's ``EvalCallback`` for a run directory ``out``: the log ``out/evaluations.npz``
        (timesteps, results, ep_lengths, successes) is replaced atomically after every
        evaluation, an earlier log is continued (resume), ``save_best(model)`` is called when an
        evaluation is the best so far by :func:`best_evaluation`'s order (success rate, then mean
        reward), and ``on_evaluation(timesteps, success_rate, mean_reward)`` after each one.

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

    return RunEvalCallback


def evaluation_key(success_rate: float, mean_reward: float) -> tuple[float, float]:
    """The order evaluations are ranked in: success rate first (NaN, no ``is_success`` recorded,
    ranks below any rate), mean reward to break ties."""
    return (-np.inf if np.isnan(success_rate) else success_rate, mean_reward)


def best_evaluation(log) -> tuple[int, tuple[float, float]] | None:
    """``(index, key)`` of the best evaluation in an EvalCallback log (``evaluations.npz``'s
    arrays: ``results`` (n_eval, episodes), optional ``successes``) by :func:`evaluation_key`,
    the first of equals (the one the callback saved); None for an empty log."""
    results = np.asarray(log["results"])
    if not len(results):
        return None
    successes = np.asarray(log["successes"]) if "successes" in log else np.empty((0,))
    rewards = results.mean(axis=1)
    rates = successes.mean(axis=1) if successes.size else np.full(len(rewards), np.nan)
    keys = [evaluation_key(float(r), float(m)) for r, m in zip(rates, rewards)]
    best = max(range(len(keys)), key=lambda i: (keys[i], -i))
    return best, keys[best]


def save_checkpoint(model, out: Path, config: RunConfig, vecnorm) -> None:
    """A complete checkpoint: files first, the ``checkpoint.json`` pointer last."""
    steps = int(model.num_timesteps)
    ckpt = out / "checkpoints"
    entry: dict[str, Any] = {"timesteps": steps, "model": f"checkpoints/model_{steps}.zip"}
    save_model(model, out / entry["model"], model_meta(config), vecnorm)
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        entry["replay_buffer"] = f"checkpoints/replay_buffer_{steps}.npz"
        save_replay_buffer(model.replay_buffer, out / entry["replay_buffer"])
    if vecnorm is not None:
        entry["vecnormalize"] = f"checkpoints/vecnormalize_{steps}.npz"
        save_vecnormalize(vecnorm, out / entry["vecnormalize"])
    with atomic_path(out / "checkpoint.json") as tmp:
        tmp.write_text(json.dumps(entry, indent=1))
    keep = set(entry.values())
    for old in ckpt.iterdir():
        if f"checkpoints/{old.name}" not in keep and not old.name.startswith("."):
            old.unlink(missing_ok=True)


# ---------------------------------------------------------------------- training
def build_config(args: argparse.Namespace, overrides: dict[str, Any] | None = None) -> RunConfig:
    """The resolved configuration of a fresh run from the command line (``overrides``: the
    hyperparameter overrides, default parsed from ``args.hyperparams``)."""
    from agents.envs import check_env_id, check_scenario

    algo_class(args.algo)
    check_env_id(args.env)
    block = resolve_config(args.algo, args.env, args.residual, args.conf_file,
                           parse_overrides(args.hyperparams) if overrides is None else overrides)
    check_values(block)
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


def one_thread() -> None:
    """One torch thread and one numba thread: torch with two threads is erratic on this CPU,
    and the native vector env's parallel kernel gains nothing on a handful of rows but stalls
    whenever another process holds the second core (parallel sweeps run one run per core)."""
    import numba
    import torch as th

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
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.residual import zero_init_actor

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
        if config.warm_start:
            warm_start(model, env, config.warm_start)
    if config.warm_start and isinstance(env, VecNormalize):
        freeze_observation_statistics(env)  # also after a resume: the checkpoint's are BC's
    vecnorm = env if isinstance(env, VecNormalize) else None
    remaining = config.n_timesteps - model.num_timesteps
    if remaining > 0:
        start = time.perf_counter()
        model.learn(remaining, callback=_callbacks(config, out, vecnorm, eval_env, on_checkpoint,
                                                   on_evaluation),
                    reset_num_timesteps=not resume, tb_log_name="run", progress_bar=progress_bar)
        _record_wall_time(out, time.perf_counter() - start)
    save_model(model, out / "final_model.zip", model_meta(config), vecnorm)
    if not (out / "best_model.zip").exists():
        save_model(model, out / "best_model.zip", model_meta(config), vecnorm)
    env.close()
    eval_env.close()
    return model


def warm_start(model, env, source: Mapping[str, Any]) -> None:
    """Start PPO ``model`` (and its ``VecNormalize`` ``env``) at the BC model ``source["model"]``:
    its policy weights and observation statistics, and ``log_std`` set to ``source["log_std"]``
    unless that is None (bc-ppo; see the module docstring)."""
    import torch as th
    from stable_baselines3.common.vec_env import VecNormalize

    bc, meta = load_model(source["model"], device=model.device)
    try:
        model.policy.load_state_dict(bc.policy.state_dict())
    except RuntimeError as exc:
        raise UserError(f"BC model {source['model']!r} does not fit the PPO policy: "
                        f"{exc}".splitlines()[0]) from None
    stats = meta.get("obs_normalization")
    if isinstance(env, VecNormalize) and stats is not None:
        env.obs_rms.mean = np.asarray(stats["mean"], dtype=np.float64)
        env.obs_rms.var = np.asarray(stats["var"], dtype=np.float64)
        env.obs_rms.count = float(stats["count"])
    if source.get("log_std") is not None:
        with th.no_grad():
            model.policy.log_std.fill_(float(source["log_std"]))


def freeze_observation_statistics(env) -> None:
    """Stop ``VecNormalize`` ``env`` updating its observation statistics (its reward statistics
    still update). bc-ppo keeps BC's: the policy was fitted on observations normalised by them,
    and letting PPO's rollouts move them shifts every input of the warm-started policy. Measured
    on the arms: with updating statistics the BC policy's 35 % fell to 0 % within 16k steps while
    its weights were still BC's (critic warm-up); frozen, it stayed at 55-75 %."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    class FrozenRunningMeanStd(RunningMeanStd):
        def update(self, arr: np.ndarray) -> None:  # frozen: the statistics stay as they are
            return None

    frozen = FrozenRunningMeanStd(shape=env.obs_rms.mean.shape)
    frozen.mean, frozen.var, frozen.count = env.obs_rms.mean, env.obs_rms.var, env.obs_rms.count
    env.obs_rms = frozen


def _record_wall_time(out: Path, seconds: float) -> None:
    """Accumulate training wall time over resumed segments in ``wall_time.json``."""
    path = out / "wall_time.json"
    total = json.loads(path.read_text())["seconds"] if path.exists() else 0.0
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps({"seconds": total + seconds}))


def write_config(config: RunConfig, out: Path) -> None:
    """``out/config.yml``, atomically: :meth:`RunConfig.to_dict` as YAML."""
    with atomic_path(out / "config.yml") as tmp:
        tmp.write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))


def read_config(out: Path) -> RunConfig:
    """The :class:`RunConfig` of the run folder ``out`` (which must hold a checkpoint): its
    ``config.yml``, as this version or an earlier one wrote it."""
    from findpath_env.scenario import load_yaml

    if not (out / "config.yml").is_file() or not (out / "checkpoint.json").is_file():
        raise UserError(f"cannot resume: {str(out)!r} has no config.yml and checkpoint.json "
                        "(no checkpoint was written yet)")
    path = out / "config.yml"
    return RunConfig.from_dict(load_yaml(path, "run configuration"), source=str(path))
