r"""Learning from the Liapunov expert: behaviour cloning, DAgger and BC as a warm start for PPO.

    findpath demos --env FindPath2Point-v0 --episodes 50 --out datasets/point-expert-v0
    findpath train --algo bc --env FindPath2Point-v0 --demos datasets/point-expert-v0 --out runs/bc
    findpath train --algo dagger --env FindPath2Point-v0 --out runs/dagger
    findpath train --algo bc-ppo --env FindPath2Point-v0 -n 500000 --out runs/bc_ppo

``imitation`` (the usual library) pins ``stable-baselines3~=2.2.1`` and ``gymnasium~=0.29`` and
cannot be installed beside this package, so this module is written on SB3's own policy class.

**The learner is PPO's policy.** An SB3 ``ActorCriticPolicy`` built by ``PPO`` with the block of
``configs/hyperparams/ppo.yml`` for the env (architecture, ``log_std_init``, observation
normalisation), overridden by the ``ppo:`` block of ``configs/hyperparams/bc.yml``. A BC or DAgger
model is therefore saved as a PPO zip (:func:`agents.model_io.save_model`, nothing pickled beyond
what SB3's ``save`` writes): ``PPO.load`` and ``findpath eval --policy model.zip`` read it, and
``--algo bc-ppo`` continues it with PPO.

**Observation normalisation.** The observations are normalised as ``VecNormalize`` does, with the
mean and variance of the initial demonstrations (SB3's ``RunningMeanStd``), stored in the model
zip like every findpath model's; DAgger keeps them frozen over its rounds.

**The loss** (``loss:`` in ``bc.yml``):

* ``nll`` (default): the negative log-likelihood ``-log pi(a* | s)`` of the expert's action
  ``a*`` under the policy's diagonal Gaussian, averaged over the minibatch. It fits the mean
  action *and* the state-independent ``log_std`` (which shrinks to the size of the residual
  error), so the policy is a proper stochastic policy for PPO to start from. ``log_std`` starts
  at the log of the expert actions' standard deviation per dimension (:func:`init_log_std`: the
  likelihood's optimum while the mean is still about constant), not at ppo.yml's
  ``log_std_init``: that is sized for exploration, and the expert's actions are much smaller
  (std ~0.016 of the bound on the points), which Adam's steps of ~``learning_rate`` would take
  thousands of updates to reach;
* ``mse``: ``mean((mu(s) - a*)^2)`` on the Gaussian's mean; ``log_std`` stays at its initial value.

Minibatches come from a ``torch.utils.data.DataLoader`` over the (state, expert action) pairs
(shuffled with a generator seeded by ``--seed``), the optimiser is ``torch.optim.Adam``.

**DAgger** (Ross, Gordon & Bagnell 2011). The data starts as the demonstrations and the policy is
fitted on them (that is BC). Then for ``dagger_rounds`` rounds: ``dagger_episodes`` episodes are
run on the native vector env, each step acting with the expert with probability
``beta_r = dagger_beta * dagger_beta_decay^r`` and with the learner's deterministic action
otherwise (``beta_0 = dagger_beta``: the expert mixed in in round 0; decay 0: the learner alone
afterwards); the expert labels every state visited; the labelled states join the data; and the
policy is trained again on all of it (continuing from its weights, ``n_epochs`` passes).
The policy kept is the best of the sequence on the rounds' own rollouts, as Ross et al.'s
guarantee is for the best (or the mixture) of the policies, not the last
(``dagger_select: best``, the default; ``last`` keeps the last): each round whose rollouts the
learner ran alone (``beta_r = 0``) measures the policy fitted so far, a last check of
``dagger_episodes`` episodes measures the final fit, and ties go to the later policy (more
data). On the points one seed in five ended at 54 % with ``last`` while its rounds had reached
100 % (docs/research/default-tiers.md). These rollouts are training data, never the held-out episodes.

**BC + PPO.** BC into ``OUT/bc/``, then ``findpath train``'s PPO run in ``OUT`` whose model starts
from the BC policy's weights and the demonstrations' normalisation statistics
(:func:`agents.training.warm_start.warm_start`). PPO's value network knows nothing yet, and the first policy updates would
follow the advantages of a random critic away from the expert's behaviour: ``critic_warmup``
(:class:`agents.residual.CriticWarmup`) keeps the actor at its BC weights while only the value
function learns, for the first ``critic_warmup`` steps. The exploration noise is the BC policy's
``log_std`` (fitted by ``nll``), or ``warm_start_log_std`` if set.
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from agents.run_config import RunConfig
from agents.user_input import UserError, output_dir, parse_key_values
from agents.training.hyperparams import IMITATION_ALGOS

LOSSES = ("nll", "mse")
#: which of DAgger's policies is kept: the best on its learner-only rollouts, or the last
DAGGER_SELECT = ("best", "last")
#: keys of a bc.yml block, each with its check
BC_KEYS: dict[str, Callable[[Any], bool]] = {
    "demo_episodes": lambda v: _is_int(v, 1),
    "loss": lambda v: v in LOSSES,
    "n_epochs": lambda v: _is_int(v, 1),
    "batch_size": lambda v: _is_int(v, 1),
    "learning_rate": lambda v: _is_number(v) and v > 0,
    "weight_decay": lambda v: _is_number(v) and v >= 0,
    "n_envs": lambda v: _is_int(v, 1),
    "dagger_rounds": lambda v: _is_int(v, 0),
    "dagger_episodes": lambda v: _is_int(v, 1),
    "dagger_beta": lambda v: _is_number(v) and 0 <= v <= 1,
    "dagger_beta_decay": lambda v: _is_number(v) and 0 <= v <= 1,
    "dagger_select": lambda v: v in DAGGER_SELECT,
    "warm_start_log_std": lambda v: v is None or (_is_number(v) and -20 <= v <= 2),
    "ppo": lambda v: isinstance(v, dict),
}
#: what each key must be (for the error message)
BC_KEY_RANGES = {
    "demo_episodes": "an integer >= 1", "loss": f"one of {list(LOSSES)}",
    "n_epochs": "an integer >= 1", "batch_size": "an integer >= 1",
    "learning_rate": "a number > 0", "weight_decay": "a number >= 0", "n_envs": "an integer >= 1",
    "dagger_rounds": "an integer >= 0", "dagger_episodes": "an integer >= 1",
    "dagger_beta": "a number in [0, 1]", "dagger_beta_decay": "a number in [0, 1]",
    "dagger_select": f"one of {list(DAGGER_SELECT)}",
    "warm_start_log_std": "null or a number in [-20, 2]",
    "ppo": "a mapping of ppo.yml keys",
}
#: keys a bc.yml block may leave out
OPTIONAL_KEYS = ("warm_start_log_std", "ppo", "dagger_select")
#: the value of an optional key a block leaves out
DEFAULTS = {"dagger_select": "best"}
#: DAgger round r's vector env is reset with seed ``seed + DAGGER_SEED_OFFSET + r * n_envs``
#: (away from the demonstrations' seeds ``seed + k`` and findpath train's evaluation seeds)
DAGGER_SEED_OFFSET = 3_000_000


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def _is_int(v: Any, minimum: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= minimum


# ---------------------------------------------------------------------- configuration
def split_overrides(items: list[str] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """``--hyperparams`` as ``(bc overrides, ppo overrides)``: ``ppo.<key>=v`` goes to PPO."""
    from agents.training.hyperparams import parse_overrides

    bc, ppo = {}, {}
    for key, value in parse_overrides(items).items():
        if key.startswith("ppo."):
            ppo[key[4:]] = value
        else:
            bc[key] = value
    return bc, ppo


def check_block(block: dict[str, Any]) -> None:
    """A :class:`UserError` naming the unknown or missing keys, or the first out-of-range key,
    of a bc.yml block (every key but the optional ones is required: bc.yml is the one place
    their values are set)."""
    unknown = sorted(set(block) - set(BC_KEYS))
    if unknown:
        raise UserError(f"unknown bc hyperparameter(s) {unknown}; known: {sorted(BC_KEYS)}")
    missing = sorted(set(BC_KEYS) - set(OPTIONAL_KEYS) - set(block))
    if missing:
        raise UserError(f"bc hyperparameter file lacks {missing} (see configs/hyperparams/bc.yml)")
    for key, ok in BC_KEYS.items():
        if key in block and not ok(block[key]):
            raise UserError(f"bc hyperparameter {key} must be {BC_KEY_RANGES[key]}, "
                            f"got {block[key]!r}")


def build_configs(args: argparse.Namespace) -> tuple[dict[str, Any], RunConfig]:
    """``(imitation config, PPO config)`` of a fresh run from the command line; the PPO config is
    what ``findpath train --algo ppo`` would resolve, with bc.yml's ``ppo:`` overrides."""
    from agents.training.configure import build_config
    from agents.training.hyperparams import resolve_config

    bc_over, ppo_over = split_overrides(args.hyperparams)
    block = resolve_config("bc", args.env, False, args.conf_file, bc_over)
    check_block(block)
    ppo_over = {**(block.pop("ppo", None) or {}), **ppo_over}
    ppo_args = argparse.Namespace(**{**vars(args), "algo": "ppo", "conf_file": None,
                                     "residual": False})
    ppo_config = build_config(ppo_args, overrides=ppo_over)
    if args.n_envs:
        block["n_envs"] = int(args.n_envs)
    config = {"algo": args.algo, "env": args.env, "scenario": args.scenario,
              "env_kwargs": ppo_config.env_kwargs, "seed": int(args.seed), "demos": args.demos,
              "hyperparams": block, "command": ppo_config.command}
    return config, ppo_config


# ---------------------------------------------------------------------- data
def _env_defaults(env_id: str) -> dict[str, Any]:
    """The keyword defaults of ``env_id``'s env class (what an option not given means)."""
    import inspect

    from agents.envs import env_class

    params = inspect.signature(env_class(env_id)).parameters
    return {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty}


def demonstrations(config: dict[str, Any], out: Path, progress: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, str]:
    """``(observations (M, n_obs), expert actions (M, 4), dataset path)`` of ``config["demos"]``,
    or of ``demo_episodes`` expert episodes collected into ``out/demos`` when it is None."""
    from agents.demos import is_dataset, load_dataset, make_demos, transitions

    path = config["demos"]
    if path is None and is_dataset(out / "demos"):
        path = str(out / "demos")
        print(f"no --demos given: using the demonstrations collected earlier in {path}")
    elif path is None:
        n = int(config["hyperparams"]["demo_episodes"])
        path = str(out / "demos")
        print(f"no --demos given: collecting {n} expert episodes into {path} (make your own with "
              f"'findpath demos --env {config['env']} --episodes N --out DIR', then --demos DIR)")
        make_demos(config["env"], config["scenario"], n, path, config["seed"], progress,
                   env_kwargs=config.get("env_kwargs"))
    dataset = load_dataset(path)
    spec = dataset.spec.env_spec
    if spec is None or spec.id != config["env"]:
        raise UserError(f"--demos {path!r} was recorded on {getattr(spec, 'id', None)}, "
                        f"not {config['env']}")
    wanted, recorded_options = dict(config.get("env_kwargs") or {}), dict(spec.kwargs or {})
    defaults = _env_defaults(config["env"])
    keys = (set(wanted) | set(recorded_options)) - {"scenario"}
    other = {k: recorded_options.get(k, defaults.get(k)) for k in sorted(keys)
             if recorded_options.get(k, defaults.get(k)) != wanted.get(k, defaults.get(k))}
    if other:
        raise UserError(f"--demos {path!r} was recorded with {other}, not the run's env options "
                        f"{ {k: wanted.get(k, defaults.get(k)) for k in other} }")
    recorded = (spec.kwargs or {}).get("scenario") or "random"
    if recorded != (config["scenario"] or "random"):
        raise UserError(f"--demos {path!r} was recorded on scenario {recorded!r}, not "
                        f"{config['scenario'] or 'random'!r}; pass --scenario {recorded}")
    obs, actions = transitions(dataset)
    return obs, actions, str(path)


# ---------------------------------------------------------------------- the learner
def make_learner(ppo_config: RunConfig):
    """``(model, venv)``: the PPO model whose policy is learnt and its SB3 VecEnv (a
    ``VecNormalize`` if ppo.yml normalises; its statistics are set by :func:`set_obs_stats`)."""
    from stable_baselines3 import PPO

    from agents.training.sb3_env import make_sb3_env
    from agents.training.sb3_kwargs import algo_kwargs

    venv = make_sb3_env(ppo_config, ppo_config.n_envs, ppo_config.seed)
    kwargs = algo_kwargs("ppo", ppo_config.hyperparams, venv.action_space.shape[0])
    try:
        model = PPO(env=venv, seed=ppo_config.seed, device=ppo_config.device, verbose=0,
                    **kwargs)
    except (TypeError, ValueError, AssertionError, KeyError) as exc:
        raise UserError(f"bad hyperparameters for the PPO policy: {exc}".splitlines()[0]) from None
    return model, venv


def set_obs_stats(venv, observations: np.ndarray) -> None:
    """Set ``venv``'s normalisation statistics (if it is a ``VecNormalize``) to those of
    ``observations`` ``(M, n_obs)``."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(venv, VecNormalize) and venv.norm_obs:
        rms = RunningMeanStd(shape=observations.shape[1:])
        rms.update(observations.astype(np.float64))
        venv.obs_rms = rms


def init_log_std(policy, actions: np.ndarray) -> None:
    """Set ``policy.log_std`` ``(4,)`` to ``log(std(actions))`` per dimension (``actions``
    ``(M, 4)``; a constant dimension gets float32's eps as its std, not ``log 0``)."""
    import torch as th

    std = np.maximum(np.std(actions, axis=0), np.finfo(np.float32).eps)
    with th.no_grad():
        policy.log_std.copy_(th.as_tensor(np.log(std), dtype=policy.log_std.dtype))


def normalizer(venv) -> Callable[[np.ndarray], np.ndarray]:
    """``obs (N, n_obs) -> normalised obs`` float32 with ``venv``'s current statistics."""
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(venv, VecNormalize):
        return lambda obs: venv.normalize_obs(np.asarray(obs)).astype(np.float32)
    return lambda obs: np.asarray(obs, dtype=np.float32)


def fit(policy, observations: np.ndarray, actions: np.ndarray, block: dict[str, Any], seed: int,
        optimizer=None, progress: bool = True, desc: str = "BC") -> tuple[list[float], Any]:
    """Train ``policy`` (an SB3 ``ActorCriticPolicy``) on normalised ``observations (M, n_obs)``
    and expert ``actions (M, 4)`` for ``n_epochs`` passes; returns ``(mean loss per epoch,
    optimizer)`` (pass the optimizer back in to continue with its state)."""
    import torch as th
    from torch.utils.data import DataLoader, TensorDataset
    from tqdm.auto import tqdm

    loss_name = block["loss"]
    data = TensorDataset(th.as_tensor(observations, dtype=th.float32),
                         th.as_tensor(actions, dtype=th.float32))
    loader = DataLoader(data, batch_size=int(block["batch_size"]), shuffle=True,
                        generator=th.Generator().manual_seed(int(seed)))
    if optimizer is None:
        optimizer = th.optim.Adam(policy.parameters(), lr=float(block["learning_rate"]),
                                  weight_decay=float(block["weight_decay"]))
    policy.set_training_mode(True)
    losses: list[float] = []
    bar = tqdm(range(int(block["n_epochs"])), desc=desc, unit="epoch", disable=not progress)
    for _ in bar:
        total, count = 0.0, 0
        for obs, act in loader:
            dist = policy.get_distribution(obs.to(policy.device))
            act = act.to(policy.device)
            if loss_name == "nll":
                loss = -dist.log_prob(act).mean()
            else:
                loss = th.mean((dist.distribution.mean - act) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(obs)
            count += len(obs)
        losses.append(total / count)
        bar.set_postfix(loss=f"{losses[-1]:.4g}")
    policy.set_training_mode(False)
    return losses, optimizer


# ---------------------------------------------------------------------- DAgger
def dagger_rollout(venv, policy_act: Callable[[np.ndarray], np.ndarray],
                   expert_act: Callable[[np.ndarray], np.ndarray], beta: float, episodes: int,
                   seed: int) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Run the beta-mixture of expert and learner on the gymnasium vector env ``venv`` until
    ``episodes`` episodes have ended; returns ``(visited observations (M, n_obs), the expert's
    actions there (M, 4), {"episodes", "success_rate", "expert_share"})``. Each step, each row
    acts with the expert with probability ``beta`` (generator seeded with ``seed``)."""
    from gymnasium.vector import AutoresetMode

    n = venv.num_envs
    rng = np.random.default_rng(seed)
    next_step = AutoresetMode(venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)) \
        is AutoresetMode.NEXT_STEP
    obs, _ = venv.reset(seed=seed)
    resetting = np.zeros(n, dtype=bool)  # rows whose step only resets (NextStep autoreset)
    visited, labels = [], []
    ended = successes = expert_steps = 0
    while ended < episodes:
        expert = expert_act(obs)
        use_expert = rng.random(n) < beta
        action = np.where(use_expert[:, None], expert, policy_act(obs)).astype(np.float32)
        acting = ~resetting
        visited.append(obs[acting].copy())
        labels.append(expert[acting])
        expert_steps += int(np.sum(use_expert & acting))
        obs, _, term, trunc, info = venv.step(action)
        done = np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool)
        done &= acting
        ended += int(done.sum())
        successes += int(np.sum(np.asarray(info["is_success"], dtype=bool) & done))
        resetting = done if next_step else np.zeros(n, dtype=bool)
    states = np.concatenate(visited)
    return states, np.concatenate(labels).astype(np.float32), {
        "episodes": ended, "success_rate": successes / ended,
        "expert_share": expert_steps / len(states)}


# ---------------------------------------------------------------------- runs
def _save(model, venv, path: Path, ppo_config: RunConfig, algo: str, demos: str) -> None:
    from agents.model_io import save_model
    from agents.training.checkpoints import model_meta

    save_model(model, path, {**model_meta(ppo_config), "imitation": algo, "demos": demos}, venv)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    from findpath_env.records import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=1))


def _write_config(out: Path, config: dict[str, Any], ppo_config: RunConfig) -> None:
    """``out/config.yml``: the resolved imitation and PPO configurations."""
    import yaml

    from findpath_env.records import atomic_path

    with atomic_path(out / "config.yml") as tmp:
        tmp.write_text(yaml.safe_dump({"imitation": config, "ppo": ppo_config.to_dict()},
                                      sort_keys=False))


def train_imitation(config: dict[str, Any], ppo_config: RunConfig, out: Path,
                    progress: bool = True) -> Path:
    """BC (``config["algo"] == "bc"``) or DAgger into ``out``: ``final_model.zip`` (a PPO zip)
    and ``imitation_log.json`` (losses per epoch; DAgger: per round samples, beta, success of the
    mixture policy). Returns the model path."""
    from agents.expert import LiapunovExpert
    from agents.training.loop import one_thread
    from agents.training.sb3_env import env_options
    from agents.vec_adapter import make_vector

    one_thread()
    block, seed = config["hyperparams"], config["seed"]
    obs, actions, demos = demonstrations(config, out, progress)
    model, venv = make_learner(ppo_config)
    set_obs_stats(venv, obs)
    if block["loss"] == "nll":
        init_log_std(model.policy, actions)
    norm = normalizer(venv)
    losses, optimizer = fit(model.policy, norm(obs), actions, block, seed, progress=progress)
    log: dict[str, Any] = {"algo": config["algo"], "loss": block["loss"],
                           "demo_samples": int(len(obs)), "bc_losses": losses, "rounds": []}
    if config["algo"] == "dagger":
        rounds = int(block["dagger_rounds"])
        rollout_env = make_vector(config["env"], int(block["n_envs"]),
                                  **env_options(ppo_config))
        expert = LiapunovExpert(rollout_env)

        def learner(o: np.ndarray) -> np.ndarray:
            return model.policy.predict(norm(o), deterministic=True)[0]

        best: dict[str, Any] = {}

        def keep_if_best(stats: dict[str, float], r: int) -> None:
            """The policy fitted so far, if the learner alone did at least as well as the best."""
            if stats["beta"] == 0 and stats["success_rate"] >= best.get("success_rate", -1.0):
                best.update(round=r, success_rate=stats["success_rate"],
                            weights=copy.deepcopy(model.policy.state_dict()))

        episodes = int(block["dagger_episodes"])
        for r in range(rounds):
            beta = float(block["dagger_beta"]) * float(block["dagger_beta_decay"]) ** r
            new_obs, new_act, stats = dagger_rollout(
                rollout_env, learner, expert.actions, beta, episodes,
                seed + DAGGER_SEED_OFFSET + r * rollout_env.num_envs)
            stats["beta"] = beta
            keep_if_best(stats, r)
            obs, actions = np.concatenate([obs, new_obs]), np.concatenate([actions, new_act])
            round_losses, optimizer = fit(model.policy, norm(obs), actions, block, seed + r + 1,
                                          optimizer, progress, desc=f"DAgger round {r}")
            log["rounds"].append({"round": r, "new_samples": int(len(new_obs)),
                                  "samples": int(len(obs)), **stats, "losses": round_losses})
        if block.get("dagger_select", DEFAULTS["dagger_select"]) == "best" and rounds:
            _, _, final = dagger_rollout(  # the final fit's check: the learner alone
                rollout_env, learner, expert.actions, 0.0, episodes,
                seed + DAGGER_SEED_OFFSET + rounds * rollout_env.num_envs)
            keep_if_best({**final, "beta": 0.0}, rounds)
            log["final_check"] = final
            if best:
                model.policy.load_state_dict(best["weights"])
                log["selected"] = {"policy_of_round": best["round"],
                                   "success_rate": best["success_rate"]}
        rollout_env.close()
    path = out / "final_model.zip"
    _save(model, venv, path, ppo_config, config["algo"], demos)
    _write_json(out / "imitation_log.json", log)
    venv.close()
    return path


def run_bc_ppo(config: dict[str, Any], ppo_config: RunConfig, out: Path,
               progress: bool = True):
    """BC into ``out/bc``, then PPO from it in ``out`` (``findpath train``'s layout)."""
    from agents.training.configure import write_config
    from agents.training.loop import train

    bc_out = output_dir(out / "bc")
    bc_config = {**config, "algo": "bc"}
    _write_config(bc_out, bc_config, ppo_config)
    source = train_imitation(bc_config, ppo_config, bc_out, progress)
    ppo_config = ppo_config.replace(warm_start={
        "model": str(source), "log_std": config["hyperparams"].get("warm_start_log_std")})
    write_config(ppo_config, out)
    return train(ppo_config, out, progress_bar=progress)


def run(args: argparse.Namespace) -> int:
    """``findpath train --algo bc|dagger|bc-ppo`` (called by :func:`agents.commands.train.run`)."""
    from agents.vec_adapter import check_env_id, check_scenario

    if args.algo not in IMITATION_ALGOS:
        raise UserError(f"--algo must be one of {list(IMITATION_ALGOS)} here, got {args.algo!r}")
    check_env_id(args.env)
    check_scenario(args.env, args.scenario,
                   parse_key_values(getattr(args, "env_kwargs", None), "--env-kwargs"))
    if args.timesteps is not None and args.algo != "bc-ppo":
        raise UserError(f"-n/--timesteps sizes PPO runs; --algo {args.algo} is sized by n_epochs "
                        "and dagger_rounds (--hyperparams)")
    config, ppo_config = build_configs(args)
    if args.demos is not None:
        from agents.demos import load_dataset

        load_dataset(args.demos)  # a bad --demos fails before anything is written
    out = Path(args.out or f"runs/{config['algo']}_{config['env']}_{config['seed']}")
    if (out / "final_model.zip").exists() or (out / "checkpoint.json").exists():
        raise UserError(f"{str(out)!r} already holds a run; choose another --out")
    out = output_dir(out)
    progress = not args.no_progress_bar
    if config["algo"] == "bc-ppo":
        model = run_bc_ppo(config, ppo_config, out, progress)
        print(f"trained bc-ppo on {config['env']}: BC, then PPO for {model.num_timesteps} steps "
              f"-> {out}")
        return 0
    _write_config(out, config, ppo_config)
    path = train_imitation(config, ppo_config, out, progress)
    log = json.loads((out / "imitation_log.json").read_text())
    samples = log["rounds"][-1]["samples"] if log["rounds"] else log["demo_samples"]
    print(f"trained {config['algo']} on {config['env']} from {samples} labelled states -> {path}")
    return 0
