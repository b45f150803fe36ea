"""``findpath eval``: evaluate the expert or a trained model on the native vector env.

    findpath eval --policy expert --env FindPath2Arm-v0 --episodes 1000 --seed 2000000 --json
    findpath eval --policy results/models/residual-sac_FindPath2Arm-v0.zip --episodes 500

Policies:

* ``expert`` — the Liapunov law in closed loop: the env's expert-in-the-loop mode with a zero
  residual, the expert recomputed in every RK4 stage (the paper's integration);
* ``expert-zoh`` — :class:`agents.expert.LiapunovExpert` acting through the plain env, its control
  held over each step (what any policy of the plain env can do);
* ``PATH.zip`` — a model written by ``findpath train`` (:mod:`agents.model_io`): its algorithm,
  env options (residual mode) and observation normalisation come from the file.

All sub-envs run in one batched call; metrics are accumulated streaming by
:mod:`agents.metrics`. ``N = min(episodes, MAX_ENVS)`` sub-envs, sub-env ``i`` reset with seed
``seed + i`` and then from its own generator, each running its share of the episodes: the same
``--episodes`` and ``--seed`` give the same episodes, bit for bit.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from agents.cli import UserError, at_least
from agents.metrics import TRAP_THRESHOLDS, EpisodeAccumulator, EpisodeTable, summarize

MAX_ENVS = 1000
EXPERT_POLICIES = ("expert", "expert-zoh")


# ---------------------------------------------------------------------- policies
def is_model_path(policy: str) -> bool:
    """Whether ``--policy`` names a model file rather than one of :data:`EXPERT_POLICIES`."""
    return policy.endswith(".zip") or Path(policy).exists()


def load_policy(policy: str, env_id: str, scenario: str | None, device: str = "cpu"
                ) -> tuple[dict[str, Any], Callable[[Any], Callable[[np.ndarray], np.ndarray]]]:
    """``(env options, make_act)``: the env options the policy needs and a factory that, given
    the vector env, returns ``act(obs (N, D)) -> actions (N, 4)``."""
    from agents.residual import residual_env_kwargs

    base = {"scenario": scenario} if scenario else {}
    if policy == "expert":
        options = {**base, **residual_env_kwargs(1.0)}
        return options, lambda venv: (lambda obs: np.zeros((obs.shape[0], 4), dtype=np.float32))
    if policy == "expert-zoh":
        def make(venv):
            from agents.expert import LiapunovExpert

            expert = LiapunovExpert(venv)
            return lambda obs: expert.predict(obs, deterministic=True)[0]
        return base, make
    if not is_model_path(policy):
        raise UserError(f"--policy must be one of {list(EXPERT_POLICIES)} or a model .zip, "
                        f"got {policy!r}")
    from agents.model_io import check_spaces, load_model, normalize_obs

    model, meta = load_model(policy, device=device)
    if meta["env"] != env_id:
        raise UserError(f"model {policy!r} was trained on {meta['env']}, not {env_id}")
    options = dict(meta.get("env_options") or {})
    if scenario:
        options["scenario"] = scenario
    stats = meta.get("obs_normalization")

    def make(venv):
        check_spaces(model, venv.single_observation_space, venv.single_action_space, policy)
        return lambda obs: model.predict(normalize_obs(obs, stats), deterministic=True)[0]
    return options, make


# ---------------------------------------------------------------------- the loop
def _view(venv) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """States ``(N, 8)``, parameters ``(N, P)``, object / gripper positions ``(N, 4)`` and
    distances to the targets ``(N, 2)`` of the vector env's rows (targets: ``params[:, :4]``
    in both systems)."""
    u = venv.unwrapped
    states, params = u.state, u.params
    pos = u.system.gripper(states, params)
    dist = np.hypot(pos[:, [0, 2]] - params[:, [0, 2]], pos[:, [1, 3]] - params[:, [1, 3]])
    return states, params, pos, dist


def run_episodes(venv, act: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int | None,
                 initial_states: np.ndarray | None = None) -> EpisodeTable:
    """Run ``episodes`` episodes on the native vector env (NextStep autoreset; ``seed + i``
    seeds sub-env ``i``) and return their table, in the order the episodes finished.
    ``initial_states`` ``(N, 8)`` starts the first episode of each row there (then
    ``episodes`` must be ``N``: one episode per row)."""
    u = venv.unwrapped
    system = u.system
    n = venv.num_envs
    idx = [system.param_names.index(k) for k in ("rp1", "rp2")]
    expert_mode = bool(u.expert_in_the_loop)
    scale = float(u.config.residual_scale) if expert_mode else 1.0
    bound = np.asarray(u.control_bound, dtype=np.float64)
    quota = episodes // n + (np.arange(n) < episodes % n)
    if initial_states is not None and episodes != n:
        raise ValueError(f"initial_states needs one episode per row ({n}), got {episodes}")
    options = None if initial_states is None else {"state": initial_states}
    obs, info = venv.reset(seed=seed, options=options)
    names = tuple(k for k in info["clearance"] if not k.startswith("_"))
    acc = EpisodeAccumulator(n, names, TRAP_THRESHOLDS[system.name])
    states, params, pos, dist = _view(venv)
    acc.begin(np.ones(n, dtype=bool), pos, dist)
    finished = np.zeros(n, dtype=np.int64)
    prev_time = np.zeros(n)
    resetting = np.zeros(n, dtype=bool)  # rows the env resets (instead of stepping) this step
    while np.any(finished < quota):
        action = np.asarray(act(obs), dtype=np.float32).reshape(n, 4)
        control = np.clip(action, -1.0, 1.0) * scale
        if expert_mode:
            control = np.clip(control + system.expert_control(states, params) / bound, -1.0, 1.0)
        obs, reward, term, trunc, info = venv.step(action)
        states, params, pos, dist = _view(venv)
        if resetting.any():
            acc.begin(resetting, pos, dist)
        done = np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool)
        time = np.asarray(info["time"], dtype=np.float64)
        active = (finished < quota) & ~resetting
        acc.update(
            active=active, dt=time - np.where(resetting, 0.0, prev_time),
            positions=pos, target_distance=dist,
            target_radius=params[:, idx], control=control,
            liapunov_rate=np.asarray(info["liapunov_rate"], dtype=np.float64),
            clearance=np.stack([np.asarray(info["clearance"][k], dtype=np.float64) for k in names],
                               axis=1),
            reward=np.asarray(reward, dtype=np.float64), done=done,
            is_success=np.asarray(info["is_success"], dtype=bool),
            violation=np.asarray(info["violation"]), time=time)
        finished += active & done
        prev_time, resetting = time, done
    return acc.table()


def evaluate(policy: str, env_id: str, scenario: str | None, episodes: int, seed: int,
             n_envs: int | None = None, device: str = "cpu") -> tuple[dict, EpisodeTable]:
    """``(summary, table)`` of ``episodes`` episodes of ``policy`` on ``env_id``."""
    from agents.vec_adapter import make_vector

    at_least(episodes, 1, "--episodes")
    if n_envs is not None:
        at_least(n_envs, 1, "--n-envs")
    options, make_act = load_policy(policy, env_id, scenario, device)
    venv = make_vector(env_id, int(n_envs or min(episodes, MAX_ENVS)), **options)
    try:
        table = run_episodes(venv, make_act(venv), episodes, seed)
    finally:
        venv.close()
    summary = summarize(table, seed=seed)
    summary.update(policy=policy, env=env_id, scenario=scenario or "random", seed=seed)
    return summary, table


# ---------------------------------------------------------------------- caching (benchmark)
def save_table(path: Path, summary: dict, table: EpisodeTable) -> None:
    """Write an evaluation (summary and per-episode table) atomically to ``path`` (.npz)."""
    from agents.model_io import atomic_path

    fields = {f: getattr(table, f) for f in EpisodeTable.__dataclass_fields__
              if f != "clearance_names"}
    with atomic_path(path, ".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **fields, clearance_names=np.array(table.clearance_names),
                     summary=np.array(json.dumps(summary)))


def load_table(path: Path) -> tuple[dict, EpisodeTable]:
    with np.load(path) as data:
        fields = {f: data[f] for f in EpisodeTable.__dataclass_fields__ if f != "clearance_names"}
        table = EpisodeTable(**fields, clearance_names=tuple(str(x) for x in data["clearance_names"]))
        return json.loads(str(data["summary"])), table


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", default="expert",
                        help="expert, expert-zoh, or a model .zip written by 'findpath train'")
    parser.add_argument("--env", default=None,
                        help="env id (default: a model's own env; FindPath2Arm-v0 for the expert)")
    parser.add_argument("--scenario", default=None, help="random (default), exampleN or a YAML path")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--n-envs", type=int, default=None, help=f"sub-envs (default min(episodes, {MAX_ENVS}))")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    from agents.vec_adapter import check_env_id

    if args.env is None:  # a model knows its env; the expert defaults to the arms
        if is_model_path(args.policy):
            from agents.model_io import read_meta

            args.env = read_meta(args.policy)["env"]
        else:
            args.env = "FindPath2Arm-v0"
    check_env_id(args.env)
    summary, _ = evaluate(args.policy, args.env, args.scenario, args.episodes, args.seed,
                          args.n_envs, args.device)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        from agents.metrics import format_summary

        print(f"{args.policy} on {args.env} ({summary['scenario']}), seed {args.seed}")
        print(format_summary(summary))
    return 0
