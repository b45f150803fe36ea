"""Why an off-policy agent from scratch stays on the hover plateau: what its policy does, what its
critic believes against the returns it really gets, what its training episodes ever saw, and what
simple reference policies earn under the same reward.

    OMP_NUM_THREADS=1 python benchmarks/offpolicy_diagnosis.py RUN_DIR [RUN_DIR ...] \\
        --episodes 100 --out results/offpolicy_zoo/diagnosis

Each ``RUN_DIR`` is a finished ``findpath train`` / ``findpath benchmark`` run of SAC or TD3
(``final_model.zip``, ``config.yml``, ``tb/``), a checkpoint of an unfinished run
(``RUN_DIR/checkpoints/model_<steps>.zip``, with the run's training log) or any model zip
(without one). For each run, on ``--episodes`` episodes from the
benchmark's held-out reset seed (one per sub-env of the native vector env, the run's own env
options):

* **the policy** (deterministic, as the EvalCallback scores it): success, violations, return,
  how far each object moved from its start and got to its target, its speed, the mean
  ``|action|``, and the share of decisions whose acceleration points against the object's
  velocity (braking: ``a . v < 0``);
* **its critic**: ``Q(s_t, pi(s_t))`` (the minimum over SB3's critics, as the target uses)
  against the discounted return actually collected from ``s_t`` (the run's ``gamma``), at the
  first decision and over all decisions of the first 30 (so that truncation at the episode's end,
  past which the critic bootstraps, is far); and ``Q(s_0, a)`` of the expert's first action;
* **the replay buffer** of a checkpoint: how its episodes ended (success bonus or violation,
  truncation);
* **the training episodes** (TensorBoard ``rollout/success_rate`` and ``rollout/ep_rew_mean``,
  which SB3 logs over its last 100 training episodes): whether a success ever entered the replay
  buffer;
* **reference policies** under the same reward and episodes: zero action (coast), uniform random
  actions (the exploration before ``learning_starts``) and the held expert, with their returns and
  discounted returns.

Writes ``<out>.json`` and ``<out>.md`` with the command, commit and machine.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

FIRST = 30  # decisions from the start over which critic and return are compared


def rollout(venv, act: Callable[[np.ndarray], np.ndarray], seed: int) -> dict[str, np.ndarray]:
    """One episode per sub-env of ``venv`` (rows stop at their first end): per decision the raw
    observations, actions, rewards, a mask of the decisions inside each episode, and per row the
    outcome."""
    n = venv.num_envs
    obs, _ = venv.reset(seed=seed)
    steps = int(venv.unwrapped.config.max_steps // venv.unwrapped.config.frame_skip) + 2 \
        if hasattr(venv.unwrapped, "config") else 10_000
    O, A, R, M = [], [], [], []
    alive = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    violation = np.full(n, "", dtype=object)
    truncated = np.zeros(n, dtype=bool)
    for _ in range(steps):
        if not alive.any():
            break
        a = np.asarray(act(obs), dtype=np.float32)
        nxt, r, term, trunc, info = venv.step(a)
        O.append(obs)
        A.append(a)
        R.append(np.where(alive, r, 0.0))
        M.append(alive.copy())
        done = (np.asarray(term) | np.asarray(trunc)) & alive
        success |= done & np.asarray(info["is_success"], dtype=bool)
        truncated |= done & np.asarray(trunc, dtype=bool)
        for i in np.flatnonzero(done):
            violation[i] = str(np.asarray(info["violation"])[i])
        alive &= ~done
        obs = nxt
    return {"obs": np.stack(O), "actions": np.stack(A), "rewards": np.stack(R),
            "mask": np.stack(M), "success": success, "violation": violation,
            "truncated": truncated}


def discounted(rewards: np.ndarray, mask: np.ndarray, gamma: float) -> np.ndarray:
    """Return-to-go ``G_t = sum_k gamma^k r_{t+k}`` within each episode, ``(T, N)``."""
    out = np.zeros_like(rewards, dtype=np.float64)
    running = np.zeros(rewards.shape[1])
    for t in range(len(rewards) - 1, -1, -1):
        running = np.where(mask[t], rewards[t] + gamma * running, 0.0)
        out[t] = running
    return out


def outcome(ep: dict[str, np.ndarray], gamma: float) -> dict[str, Any]:
    """Success, violation shares, return and discounted return of a rollout's episodes."""
    ret = ep["rewards"].sum(axis=0)
    g0 = discounted(ep["rewards"], ep["mask"], gamma)[0]
    kinds = [v for v in ep["violation"] if v]
    return {"episodes": int(len(ret)), "success_rate": float(ep["success"].mean()),
            "violation_rate": float(len(kinds) / len(ret)),
            "violation_types": {k: kinds.count(k) / len(ret) for k in sorted(set(kinds))},
            "truncated_rate": float(ep["truncated"].mean()),
            "return_mean": float(ret.mean()), "discounted_return_mean": float(g0.mean()),
            "decisions_mean": float(ep["mask"].sum(axis=0).mean())}


def behaviour(ep: dict[str, np.ndarray]) -> dict[str, Any]:
    """What the objects did (point masses: observation columns of FindPath2Point-v0)."""
    obs, act, mask = ep["obs"], ep["actions"], ep["mask"]
    last = mask.sum(axis=0) - 1
    rows = np.arange(obs.shape[1])
    out: dict[str, Any] = {"mean_abs_action": float(np.abs(act)[mask].mean())}
    for k, (pos, vel, acc) in enumerate((((0, 1), (2, 3), (0, 1)), ((4, 5), (6, 7), (2, 3)))):
        rel = obs[:, :, list(pos)]                        # object relative to its target
        v = obs[:, :, list(vel)]
        a = act[:, :, list(acc)]
        moved = np.linalg.norm(rel[last, rows] - rel[0, rows], axis=-1)
        dist0 = np.linalg.norm(rel[0], axis=-1)
        dist_end = np.linalg.norm(rel[last, rows], axis=-1)
        speed = np.linalg.norm(v, axis=-1)
        moving = mask & (speed > 0.1)
        brake = (np.sum(a * v, axis=-1) < 0) & moving
        out[f"object_{k + 1}"] = {
            "start_distance_to_target_median": float(np.median(dist0)),
            "end_distance_to_target_median": float(np.median(dist_end)),
            "displacement_median": float(np.median(moved)),
            "speed_median": float(np.median(speed[mask])),
            "speed_at_end_median": float(np.median(speed[last, rows])),
            "braking_share": float(brake.sum() / max(moving.sum(), 1)),
        }
    return out


def training_log(run_dir: Path) -> dict[str, Any]:
    """SB3's training-episode log (last-100-episode means) from the run's TensorBoard files."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, Any] = {}
    for tag in ("rollout/success_rate", "rollout/ep_rew_mean", "rollout/ep_len_mean",
                "train/ent_coef", "train/critic_loss", "train/actor_loss"):
        steps, values = [], []
        for events in sorted((run_dir / "tb").rglob("events.out.tfevents.*")):
            acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
            acc.Reload()
            if tag in acc.Tags().get("scalars", []):
                for e in acc.Scalars(tag):
                    steps.append(e.step)
                    values.append(e.value)
        if values:
            out[tag] = {"steps": steps, "values": values, "max": float(max(values)),
                        "last": float(values[-1])}
    return out


def replay_buffer_episodes(checkpoint: Path) -> dict[str, Any] | None:
    """How the episodes in a checkpoint's replay buffer (``replay_buffer_<steps>.npz`` beside
    ``checkpoint``) ended: terminations with a positive last reward (the success bonus) or not
    (violations), and truncations (SB3's ``timeouts``)."""
    files = sorted(checkpoint.parent.glob("replay_buffer_*.npz"))
    if not files:
        return None
    with np.load(files[-1]) as data:
        n = len(data["rewards"]) if bool(data["full"]) else int(data["pos"])
        r, done, timeout = (data[k][:n].ravel() for k in ("rewards", "dones", "timeouts"))
    end = (done > 0) & ~(timeout > 0)
    return {"file": files[-1].name, "transitions": int(n), "truncations": int((timeout > 0).sum()),
            "terminations_positive": int((end & (r > 0)).sum()),
            "terminations_negative": int((end & (r <= 0)).sum()),
            "max_reward": float(r.max())}


def diagnose(run_dir: Path, episodes: int, seed: int) -> dict[str, Any]:
    import torch as th

    from agents.envs import make_vector
    from agents.expert import LiapunovExpert
    from agents.model_io import load_model, normalize_obs

    model_file = run_dir if run_dir.suffix == ".zip" else run_dir / "final_model.zip"
    # a run's own model, or a checkpoint of an unfinished run (``RUN/checkpoints/model_N.zip``):
    # the training log is the run's; a model zip elsewhere has none
    log_dir = run_dir if run_dir.suffix != ".zip" else (
        run_dir.parent.parent if run_dir.parent.name == "checkpoints" else None)
    model, meta = load_model(model_file)
    stats = meta.get("obs_normalization")
    gamma = float(model.gamma)
    options = dict(meta.get("env_options") or {})
    venv = make_vector(meta["env"], episodes, **options)
    expert = LiapunovExpert(venv)

    def q_values(obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        with th.no_grad():
            qs = model.critic(th.as_tensor(normalize_obs(obs, stats)), th.as_tensor(actions))
        return th.min(th.cat(qs, dim=1), dim=1).values.numpy()

    policy = lambda o: model.predict(normalize_obs(o, stats), deterministic=True)[0]
    ep = rollout(venv, policy, seed)
    T = ep["obs"].shape[0]
    q = np.stack([q_values(ep["obs"][t], ep["actions"][t]) for t in range(T)])
    g = discounted(ep["rewards"], ep["mask"], gamma)
    first = ep["mask"].copy()
    first[FIRST:] = False
    s0 = ep["obs"][0]
    result = {
        "run": str(run_dir), "algo": meta["algo"], "env": meta["env"], "seed": meta.get("seed"),
        "num_timesteps": meta.get("num_timesteps"), "gamma": gamma,
        "policy": {**outcome(ep, gamma), **behaviour(ep)},
        "critic": {
            "q_start_mean": float(q[0].mean()), "return_start_mean": float(g[0].mean()),
            f"q_first{FIRST}_mean": float(q[first].mean()),
            f"return_first{FIRST}_mean": float(g[first].mean()),
            "q_return_correlation_first": float(np.corrcoef(q[first], g[first])[0, 1])
            if first.sum() > 2 else None,
            "q_start_expert_action_mean": float(q_values(s0, expert.actions(s0)).mean()),
            "q_start_zero_action_mean": float(q_values(s0, np.zeros_like(ep["actions"][0])).mean()),
        },
        "training": {} if log_dir is None else {
            k: {kk: v[kk] for kk in ("max", "last")} | {"points": len(v["values"]),
                                                       "steps": v["steps"], "values": v["values"]}
            for k, v in training_log(log_dir).items()},
    }
    rng = np.random.default_rng(0)
    refs = {"zero action (coast)": lambda o: np.zeros((len(o), 4), dtype=np.float32),
            "uniform random": lambda o: rng.uniform(-1, 1, (len(o), 4)).astype(np.float32),
            "expert (held)": lambda o: expert.actions(o)}
    if run_dir.suffix == ".zip" and run_dir.parent.name == "checkpoints":
        result["replay_buffer"] = replay_buffer_episodes(run_dir)
    result["references"] = {}
    for name, act in refs.items():
        ref = rollout(venv, act, seed)
        result["references"][name] = {**outcome(ref, gamma), **behaviour(ref)}
    venv.close()
    return result


def markdown(results: list[dict], header: dict) -> str:
    lines = ["# Off-policy from scratch: what the policy and its critic do", "", header["markdown"],
             "", f"Deterministic policy of each run's `final_model.zip` on the same held-out "
             f"episodes; Q is the minimum of the critics at the policy's action; \"return\" is the "
             f"discounted return actually collected from that state (the run's gamma); the first "
             f"{FIRST} decisions of each episode are compared (truncation far). Training "
             "success: SB3's `rollout/success_rate` (last 100 training episodes), its maximum over "
             "the run.", "",
             "| run | steps | success | violations | return | Q(s0, pi) | G0 | "
             f"Q / G first {FIRST} | corr | Q(s0, expert a) | Q(s0, 0) | max training success | "
             "moved (obj 1 / 2) | end dist to target | braking share | mean abs action |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        p, c = r["policy"], r["critic"]
        o1, o2 = p["object_1"], p["object_2"]
        train = r["training"].get("rollout/success_rate", {}).get("max")
        lines.append(
            f"| {r['algo']} seed {r['seed']} | {r['num_timesteps']} | {p['success_rate']:.2f} | "
            f"{p['violation_rate']:.2f} | {p['return_mean']:.2f} | {c['q_start_mean']:.2f} | "
            f"{c['return_start_mean']:.2f} | {c[f'q_first{FIRST}_mean']:.2f} / "
            f"{c[f'return_first{FIRST}_mean']:.2f} | "
            f"{c['q_return_correlation_first'] if c['q_return_correlation_first'] is None else round(c['q_return_correlation_first'], 2)} | "
            f"{c['q_start_expert_action_mean']:.2f} | {c['q_start_zero_action_mean']:.2f} | "
            f"{'–' if train is None else f'{train:.2f}'} | "
            f"{o1['displacement_median']:.1f} / {o2['displacement_median']:.1f} | "
            f"{o1['end_distance_to_target_median']:.1f} / {o2['end_distance_to_target_median']:.1f} | "
            f"{o1['braking_share']:.2f} / {o2['braking_share']:.2f} | {p['mean_abs_action']:.2f} |")
    for r in results:
        rb = r.get("replay_buffer")
        if rb:
            lines.append(f"\n{r['algo']} seed {r['seed']}'s replay buffer ({rb['file']}): "
                         f"{rb['transitions']} transitions; episodes ended by a termination with the "
                         f"success bonus {rb['terminations_positive']}, by a violation "
                         f"{rb['terminations_negative']}, by truncation {rb['truncations']}; largest "
                         f"reward {rb['max_reward']:.2f}.")
        tr = r["training"].get("rollout/ep_len_mean")
        if tr:
            pairs = list(zip(tr["steps"], tr["values"], r["training"]["rollout/ep_rew_mean"]["values"]))
            picks = pairs[:: max(1, len(pairs) // 8)] + [pairs[-1]]
            lines.append(f"\n{r['algo']} seed {r['seed']}'s training episodes (SB3's last-100 means, "
                         "transitions: length / return): " + ", ".join(
                             f"{s // 1000}k: {l:.0f} / {w:.1f}" for s, l, w in picks))
        ent = r["training"].get("train/ent_coef")
        if ent:
            picks = list(zip(ent["steps"], ent["values"]))
            picks = picks[:: max(1, len(picks) // 8)] + [picks[-1]]
            lines.append(f"\n{r['algo']} seed {r['seed']}'s entropy coefficient: " + ", ".join(
                f"{s // 1000}k: {v:.2f}" for s, v in picks))
    lines += ["", "Reference policies on the same episodes and reward (first run's env options):", "",
              "| policy | success | violations (types) | truncated | return | discounted return | "
              "decisions | moved (obj 1 / 2) | end dist to target |", "|---|---|---|---|---|---|---|---|---|"]
    for name, ref in results[0]["references"].items():
        types = ", ".join(f"{k} {v:.2f}" for k, v in ref["violation_types"].items())
        lines.append(
            f"| {name} | {ref['success_rate']:.2f} | {ref['violation_rate']:.2f} ({types or '–'}) | "
            f"{ref['truncated_rate']:.2f} | {ref['return_mean']:.2f} | "
            f"{ref['discounted_return_mean']:.2f} | {ref['decisions_mean']:.0f} | "
            f"{ref['object_1']['displacement_median']:.1f} / {ref['object_2']['displacement_median']:.1f} | "
            f"{ref['object_1']['end_distance_to_target_median']:.1f} / "
            f"{ref['object_2']['end_distance_to_target_median']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="finished SAC / TD3 run directories")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=None,
                        help="first reset seed (default the benchmark's held-out seed)")
    parser.add_argument("--out", default="results/offpolicy_zoo/diagnosis")
    args = parser.parse_args(argv)

    from agents.sweeps.benchmark.heldout import HELDOUT_SEED
    from agents.training.loop import one_thread
    from findpath_env.records import atomic_write, provenance

    one_thread()
    seed = HELDOUT_SEED if args.seed is None else args.seed
    results = [diagnose(Path(r), args.episodes, seed) for r in args.runs]
    header = provenance("python benchmarks/offpolicy_diagnosis.py "
                        + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:])))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out.with_suffix(".json"), json.dumps({"provenance": header, "runs": results},
                                                      indent=1, default=float))
    atomic_write(out.with_suffix(".md"), markdown(results, header))
    print(markdown(results, header))
    return 0


if __name__ == "__main__":
    sys.exit(main())
