"""SBX (JAX) against SB3 (torch): training throughput of the same algorithm, hyperparameters and
network on the same env, side by side in one run.

    OMP_NUM_THREADS=1 nice -n 10 python benchmarks/sbx_throughput.py [--seconds 20] [--rounds 2]

Pairs: SB3's ``sac``, ``td3``, ``ppo`` against SBX's ``sbx-sac``, ``sbx-td3``, ``sbx-ppo``, and
sb3-contrib's CrossQ against ``sbx-crossq``, each with the block of the hyperparameter file
both read for ``FindPath2Point-v0`` (``configs/hyperparams/<algo>.yml``; ``sbx-crossq.yml`` for
CrossQ): the same sub-envs, replay ratio, batch, network and ``VecNormalize``. SAC also runs
at SB3's and rl-baselines3-zoo's defaults for such tasks (one gradient step per transition,
[256, 256], one env), the budget a fair off-policy row needs.

Each learner is built and warmed up first (``learning_starts`` and the first updates, with
SBX's JIT compilation: reported as ``warmup_s``), then the two learners of a pair take turns,
``--rounds`` times, at ``--seconds`` of ``learn`` each (a callback stops it), the order swapped
every round so that both see the same machine load. Throughput is env steps per second of
``learn`` (rollouts and updates; no EvalCallback), the median over rounds. torch, numba and XLA
each run on one thread (:func:`agents.training.loop.one_thread`, :mod:`agents.sbx_state`).
Writes ``results/sbx_throughput.json`` and ``.md`` with the command, commit and machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm

from agents.model_io import algo_class
from agents.run_config import RunConfig
from agents.sbx_state import require_sbx
from agents.training.hyperparams import resolve_config
from agents.training.loop import one_thread
from agents.training.sb3_env import make_sb3_env
from agents.training.sb3_kwargs import algo_kwargs, parse_policy_kwargs
from findpath_env.records import atomic_write, provenance

ENV = "FindPath2Point-v0"
#: SB3's (and rl-baselines3-zoo's) SAC defaults for small continuous tasks: one gradient step
#: per transition on one env, [256, 256] networks
ZOO_DEFAULT_SAC = {"n_envs": 1, "train_freq": 1, "gradient_steps": 1, "batch_size": 256,
                   "learning_starts": 1000, "policy_kwargs": "dict(net_arch=[256, 256])"}
#: (name, SB3 learner, SBX learner, block overrides)
PAIRS = (("sac", "sac", "sbx-sac", {}), ("td3", "td3", "sbx-td3", {}), ("ppo", "ppo", "sbx-ppo", {}),
         ("crossq", "sb3-contrib-crossq", "sbx-crossq", {}),
         ("sac-zoo-defaults", "sac", "sbx-sac", ZOO_DEFAULT_SAC))


class TurnClock(BaseCallback):
    """Ends ``learn`` once ``seconds`` have passed, and marks ``(time, num_timesteps)`` at every
    rollout start: between two marks lie whole cycles of collection and updates."""

    def __init__(self, seconds: float):
        super().__init__()
        self.seconds, self.marks = seconds, []

    def _on_training_start(self) -> None:
        self.deadline = time.perf_counter() + self.seconds

    def _on_rollout_start(self) -> None:
        self.marks.append((time.perf_counter(), int(self.model.num_timesteps)))

    def _on_step(self) -> bool:
        return time.perf_counter() < self.deadline


def build(learner: str, block: dict[str, Any]):
    """``(model, n_envs)`` of ``learner`` with ``block`` on :data:`ENV` (seed 0)."""
    # what the env needs of a run: its block (env_kwargs, normalize)
    config = RunConfig(algo="sac", env=ENV, scenario=None, seed=0, residual=False,
                       n_envs=int(block["n_envs"]), n_timesteps=1, eval_freq=1, eval_episodes=1,
                       save_freq=1, device="cpu", hyperparams=block,
                       command="benchmarks/sbx_throughput.py")
    env = make_sb3_env(config, int(block["n_envs"]), 0)
    n_actions = env.action_space.shape[0]
    if learner == "sb3-contrib-crossq":
        from sb3_contrib import CrossQ

        kwargs = algo_kwargs("sbx-crossq", block, n_actions)
        kwargs["policy_kwargs"] = parse_policy_kwargs(block.get("policy_kwargs"))
        return CrossQ(env=env, seed=0, verbose=0, **kwargs)
    return algo_class(learner)(env=env, seed=0, verbose=0, **algo_kwargs(learner, block, n_actions))


def warm_up(model, block: dict[str, Any]) -> float:
    """Wall seconds of the first ``learn``: past ``learning_starts`` and eight rounds of updates
    (off-policy), or two rollouts and their updates (PPO)."""
    n_envs = int(block["n_envs"])
    if "n_steps" in block:
        steps = 2 * int(block["n_steps"]) * n_envs
    else:
        steps = int(block.get("learning_starts", 0)) + 8 * n_envs * int(block.get("train_freq", 1))
    start = time.perf_counter()
    model.learn(steps)
    return time.perf_counter() - start


def timed(model, seconds: float) -> dict[str, float]:
    """Env steps per second over the whole collection-and-update cycles of ``seconds`` of
    ``learn`` (:class:`TurnClock`)."""
    clock = TurnClock(seconds)
    model.learn(10**9, callback=clock, reset_num_timesteps=False)
    if len(clock.marks) < 2:
        raise SystemExit(f"--seconds {seconds:g} holds less than one update cycle; raise it")
    (t0, n0), (t1, n1) = clock.marks[0], clock.marks[-1]
    return {"steps": n1 - n0, "wall_s": t1 - t0, "steps_per_s": (n1 - n0) / (t1 - t0)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=20.0, help="seconds of learn per turn")
    p.add_argument("--rounds", type=int, default=2, help="turns per learner")
    p.add_argument("--pairs", default=",".join(name for name, *_ in PAIRS),
                   help="comma list of " + ", ".join(name for name, *_ in PAIRS))
    p.add_argument("--out", default="results/sbx_throughput")
    args = p.parse_args(argv)
    wanted = [s.strip() for s in args.pairs.split(",") if s.strip()]
    unknown = [w for w in wanted if w not in {name for name, *_ in PAIRS}]
    if unknown or args.seconds <= 0 or args.rounds < 1:
        p.error(f"--pairs from {[n for n, *_ in PAIRS]} (got {unknown}), --seconds > 0, "
                "--rounds >= 1")
    require_sbx("benchmarks/sbx_throughput.py")  # before anything imports JAX: one XLA thread
    one_thread()
    load_before = os.getloadavg()
    rows = []
    pairs = [pair for pair in PAIRS if pair[0] in wanted]
    bar = tqdm(total=len(pairs) * (2 + 2 * args.rounds), desc="sbx throughput", unit="segment")
    for name, sb3, sbx, overrides in pairs:
        block = {**resolve_config(sbx, ENV, False, None, {}), **overrides}
        models, row = {}, {"pair": name, "env": ENV, "block": block, "learners": {}}
        for learner in (sb3, sbx):
            bar.set_postfix_str(f"{learner} warm-up")
            models[learner] = build(learner, block)
            row["learners"][learner] = {"warmup_s": warm_up(models[learner], block), "rounds": []}
            bar.update()
        for r in range(args.rounds):
            for learner in ((sb3, sbx) if r % 2 == 0 else (sbx, sb3)):
                bar.set_postfix_str(f"{learner} round {r + 1}")
                row["learners"][learner]["rounds"].append(timed(models[learner], args.seconds))
                bar.update()
        for learner in (sb3, sbx):
            entry = row["learners"][learner]
            entry["steps_per_s"] = statistics.median(t["steps_per_s"] for t in entry["rounds"])
            models[learner].get_env().close()
        row["sbx_over_sb3"] = row["learners"][sbx]["steps_per_s"] / row["learners"][sb3]["steps_per_s"]
        rows.append(row)
        tqdm.write(f"{name}: {sb3} {row['learners'][sb3]['steps_per_s']:.0f} steps/s, {sbx} "
                   f"{row['learners'][sbx]['steps_per_s']:.0f} steps/s ({row['sbx_over_sb3']:.2f}x)")
    bar.close()
    command = "python benchmarks/sbx_throughput.py " + " ".join(sys.argv[1:] if argv is None else argv)
    header = provenance(command)
    header["load_average"] = {"start": list(load_before), "end": list(os.getloadavg())}
    out = Path(args.out)
    atomic_write(out.with_suffix(".json"), json.dumps(
        {"provenance": header, "seconds_per_turn": args.seconds, "rounds": args.rounds,
         "rows": rows}, indent=1))
    atomic_write(out.with_suffix(".md"), markdown(rows, header, args))
    print(f"-> {out.with_suffix('.json')}, {out.with_suffix('.md')}")
    return 0


def markdown(rows: list[dict], header: dict, args) -> str:
    lines = ["# SBX (JAX) against SB3 (torch): training throughput", "", header["markdown"], "",
             f"`{ENV}`, each pair with the same hyperparameter block and network; env steps per "
             f"second of `learn` (rollouts and updates, no EvalCallback), the median of "
             f"{args.rounds} turns of {args.seconds:g} s taken in alternation after a warm-up "
             "(`warmup_s`: `learning_starts` and the first updates, with SBX's JIT "
             "compilation). torch, numba and XLA on one thread each. Load average (1, 5, 15 min) "
             f"{_load(header, 'start')} at the start, {_load(header, 'end')} at the end: the "
             "machine is shared, and the turns alternate so that both learners of a pair see "
             "the same load.", "",
             "| pair | n_envs | train_freq x gradient_steps | network | SB3 steps/s | SBX steps/s "
             "| SBX / SB3 | SB3 warm-up s | SBX warm-up s |", "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        (sb3, a), (sbx, b) = row["learners"].items()
        block = row["block"]
        replay = f"{block.get('train_freq', '–')} x {block.get('gradient_steps', '–')}" \
            if "train_freq" in block else f"n_steps {block['n_steps']}, {block['n_epochs']} epochs"
        net = parse_policy_kwargs(block.get("policy_kwargs")).get("net_arch")
        lines.append(f"| {row['pair']} ({sb3} / {sbx}) | {block['n_envs']} | {replay} | {net} | "
                     f"{a['steps_per_s']:.0f} | {b['steps_per_s']:.0f} | {row['sbx_over_sb3']:.2f} "
                     f"| {a['warmup_s']:.1f} | {b['warmup_s']:.1f} |")
    return "\n".join(lines) + "\n"


def _load(header: dict, when: str) -> str:
    return ", ".join(f"{x:.1f}" for x in header["load_average"][when])


if __name__ == "__main__":
    sys.exit(main())
