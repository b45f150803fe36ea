"""``findpath benchmark``: train every baseline, evaluate it on held-out episodes, write the table.

    findpath benchmark --timesteps 30000 --seeds 3 --eval-episodes 500 --jobs 2

Policies: ``ppo``, ``sac``, ``td3`` from scratch and ``residual-ppo``, ``residual-sac``,
``residual-td3`` on the expert, on each env (random scenarios), ``--seeds`` seeds each. Steps:

1. **train** each run with ``findpath train`` in a subprocess (``--jobs`` at a time, one torch
   thread each) into ``<runs>/<policy>/<env>/seed<k>/``; a run with ``final_model.zip`` is
   finished and skipped, one with a checkpoint is resumed: an interrupted sweep resumes;
2. **evaluate** each run's ``best_model.zip`` (chosen by the EvalCallback on its own seeds) on
   ``--eval-episodes`` held-out episodes: reset seeds from :data:`HELDOUT_SEED`, disjoint from
   training seeds (``seed + i``, i < n_envs) and EvalCallback seeds (``1e6 + seed + i``); the same
   episodes for every policy, and for the expert's rows (closed loop, and zero-order hold);
3. **report**: ``benchmark.json`` (a list of rows, pooled over seeds, with 95 % bootstrap CIs
   and per-seed success rates), ``benchmark.md`` (table, budgets, wall times) and
   ``learning_curves_<env>.png`` (EvalCallback success rate vs steps, mean over seeds with a
   bootstrap CI across seeds); each policy/env's model with the best EvalCallback reward is copied
   to ``models/<policy>_<env>.zip``; the row's ``model_metrics`` are that model's own held-out
   metrics, which ``findpath eval --policy models/<x>.zip --episodes E --seed HELDOUT_SEED``
   reproduces exactly.

Nothing is tuned on the held-out episodes: hyperparameters live in ``configs/hyperparams``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.cli import UserError, at_least, output_dir

POLICIES = ("ppo", "sac", "td3", "residual-ppo", "residual-sac", "residual-td3")
ENVS = ("FindPath2Point-v0", "FindPath2Arm-v0")
#: first reset seed of the held-out episodes (sub-env i of the evaluation gets HELDOUT_SEED + i)
HELDOUT_SEED = 2_000_000
#: the committed model's own held-out metrics in each row (what ``findpath eval`` reproduces)
MODEL_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
                 "time_to_target", "min_clearance", "return")
#: metrics copied into each row (value and ``_ci``)
ROW_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
               "time_to_target", "path_ratio", "min_clearance", "control_effort",
               "liapunov_increase_share", "return")


@dataclass(frozen=True)
class Run:
    policy: str
    env: str
    seed: int

    @property
    def algo(self) -> str:
        return self.policy.removeprefix("residual-")

    @property
    def residual(self) -> bool:
        return self.policy.startswith("residual-")

    def dir(self, runs: Path) -> Path:
        return runs / self.policy / self.env / f"seed{self.seed}"


def _split(value: str, allowed: tuple[str, ...], what: str) -> list[str]:
    items = [v.strip() for v in value.split(",") if v.strip()]
    bad = [v for v in items if v not in allowed]
    if bad or not items:
        raise UserError(f"unknown {what} {bad or value!r}; choose from {list(allowed)}")
    return items


# ---------------------------------------------------------------------- training
def train_command(run: Run, out: Path, args: argparse.Namespace) -> list[str]:
    """The ``findpath train`` command line of one run (fresh or resumed)."""
    cmd = [sys.executable, "-c", "import sys; from agents.cli import main; sys.exit(main(sys.argv[1:]))",
           "train", "--out", str(out), "--no-progress-bar"]
    if (out / "checkpoint.json").exists():
        return cmd + ["--resume"]
    cmd += ["--algo", run.algo, "--env", run.env, "--seed", str(run.seed),
            "--eval-freq", str(args.eval_freq), "--eval-episodes", str(args.callback_episodes),
            "--save-freq", str(args.save_freq)]
    if args.timesteps:
        cmd += ["-n", str(args.timesteps)]
    if run.residual:
        cmd.append("--residual")
    if args.conf_file:
        cmd += ["--conf-file", args.conf_file]
    return cmd


def _train_one(run: Run, runs: Path, args: argparse.Namespace) -> tuple[Run, int]:
    out = run.dir(runs)
    if (out / "final_model.zip").exists():
        return run, 0
    if out.exists() and not (out / "checkpoint.json").exists():
        shutil.rmtree(out)  # started but never checkpointed: start again
    out.parent.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    log = out.parent / f"seed{run.seed}.log"
    with open(log, "a") as fh:
        proc = subprocess.run(train_command(run, out, args), stdout=fh, stderr=subprocess.STDOUT,
                              env=env, cwd=os.getcwd())
    return run, proc.returncode


def train_all(runs_list: list[Run], runs: Path, args: argparse.Namespace) -> None:
    todo = [r for r in runs_list if not (r.dir(runs) / "final_model.zip").exists()]
    print(f"benchmark: {len(runs_list) - len(todo)} runs finished, {len(todo)} to train")
    failed = []
    with ThreadPoolExecutor(max_workers=max(args.jobs, 1)) as pool:
        for run, code in pool.map(lambda r: _train_one(r, runs, args), todo):
            log = run.dir(runs).parent / f"seed{run.seed}.log"
            status = "done" if code == 0 else f"FAILED (exit {code}, see {log})"
            print(f"  train {run.policy:13s} {run.env:18s} seed {run.seed}: {status}", flush=True)
            if code != 0:
                failed.append(f"{run.policy}/{run.env}/seed{run.seed}")
    if failed:
        raise UserError(f"{len(failed)} training run(s) failed ({', '.join(failed)}); "
                        "fix and rerun: finished runs are kept")


# ---------------------------------------------------------------------- evaluation
def _evaluated(path: Path, policy: str, env: str, episodes: int, seed: int):
    """``(summary, table)`` of a cached held-out evaluation, recomputed when missing/stale."""
    from agents.evaluate import evaluate, load_table, save_table

    cache = path / f"heldout_{episodes}_{seed}.npz"
    if cache.exists():
        return load_table(cache)
    summary, table = evaluate(policy, env, None, episodes, seed)
    save_table(cache, summary, table)
    return summary, table


def _curve(run_dirs: list[Path]) -> dict[str, list] | None:
    """EvalCallback success rate (reward if no success recorded) over seeds: mean and CI."""
    from agents.metrics import bootstrap_ci

    curves = []
    for d in run_dirs:
        log = d / "evaluations.npz"
        if not log.exists():
            continue
        with np.load(log) as data:
            key = "successes" if "successes" in data and data["successes"].size else "results"
            curves.append((data["timesteps"], data[key].mean(axis=1), key))
    if not curves:
        return None
    n = min(len(c[0]) for c in curves)
    steps = curves[0][0][:n]
    values = np.stack([c[1][:n] for c in curves])
    rng = np.random.default_rng(0)
    ci = [bootstrap_ci(values[:, j], rng) for j in range(n)] if len(curves) > 1 else \
        [(v, v) for v in values[0]]
    return {"timesteps": steps.tolist(), "mean": values.mean(axis=0).tolist(),
            "lo": [c[0] for c in ci], "hi": [c[1] for c in ci], "quantity": curves[0][2]}


def _best_dir(run_dirs: list[Path]) -> Path:
    """The seed whose EvalCallback (not held-out) mean reward was best."""
    def best(d: Path) -> float:
        log = d / "evaluations.npz"
        if not log.exists():
            return -np.inf
        with np.load(log) as data:
            return float(np.max(data["results"].mean(axis=1))) if len(data["results"]) else -np.inf
    return max(run_dirs, key=best)


def _row(policy: str, env: str, summary: dict, seeds: list[int], extra: dict[str, Any]) -> dict:
    row: dict[str, Any] = {"policy": policy, "env": env, "seeds": seeds,
                           "episodes": summary["episodes"]}
    for m in ROW_METRICS:
        row[m], row[f"{m}_ci"] = summary[m], summary[f"{m}_ci"]
    row["violation_rate_by_type"] = summary["violation_rate_by_type"]
    row.update(extra)
    return row


def report_rows(runs_list: list[Run], runs: Path, out: Path, args) -> tuple[list[dict], dict]:
    """Evaluate everything (cached) and build the rows and learning curves."""
    from agents.metrics import EpisodeTable, summarize

    rows, curves = [], {}
    for env in args.envs:
        for expert in ("expert", "expert-zoh"):
            summary, _ = _evaluated(runs / expert / env, expert, env, args.eval_episodes, HELDOUT_SEED)
            rows.append(_row(expert, env, summary, [], {"model": None}))
        for policy in args.algos:
            group = [r for r in runs_list if r.policy == policy and r.env == env]
            dirs = [r.dir(runs) for r in group]
            evaluated = [_evaluated(d, str(d / "best_model.zip"), env, args.eval_episodes,
                                    HELDOUT_SEED) for d in dirs]
            pooled = summarize(EpisodeTable.concatenate([t for _, t in evaluated]), seed=0)
            best = _best_dir(dirs)
            best_summary = evaluated[dirs.index(best)][0]
            model = out / "models" / f"{policy}_{env}.zip"
            shutil.copyfile(best / "best_model.zip", model.with_suffix(".tmp"))
            os.replace(model.with_suffix(".tmp"), model)
            wall = [json.loads((d / "wall_time.json").read_text())["seconds"]
                    if (d / "wall_time.json").exists() else None for d in dirs]
            cfg = _read_yaml(dirs[0] / "config.yml")
            rows.append(_row(policy, env, pooled, [r.seed for r in group], {
                "success_rate_per_seed": [s["success_rate"] for s, _ in evaluated],
                "model": str(model), "model_seed": group[dirs.index(best)].seed,
                "model_metrics": {m: best_summary[m] for m in MODEL_METRICS},
                "timesteps": cfg.get("n_timesteps"), "n_envs": cfg.get("n_envs"),
                "train_wall_time_s": wall,
            }))
            curves[(policy, env)] = _curve(dirs)
    return rows, curves


def _read_yaml(path: Path) -> dict:
    import yaml

    return yaml.safe_load(path.read_text()) if path.exists() else {}


# ---------------------------------------------------------------------- writing
def _fmt(v, ci, digits=3) -> str:
    if v is None:
        return "–"
    return f"{v:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _types(row: dict) -> str:
    """`` (extension 0.40, links 0.10)``: the violation types of a row, most frequent first."""
    types = sorted(row["violation_rate_by_type"].items(), key=lambda kv: -kv[1])
    return f" ({', '.join(f'{k} {v:.2f}' for k, v in types)})" if types else ""


def write_markdown(rows: list[dict], out: Path, header: dict, budget: dict, pngs: list[str]) -> None:
    from findpath_env.records import atomic_write

    lines = ["# RL baselines against the Liapunov expert", "", header["markdown"], "",
             f"Budget: {budget['timesteps']} env steps per run (0: the YAML's n_timesteps), "
             f"seeds {budget['seeds']}, {budget['eval_episodes']} held-out episodes per model "
             f"(reset seeds from {HELDOUT_SEED}), sweep wall time {budget['wall_time_s']:.0f} s. "
             "Rates and means pooled over seeds, 95 % bootstrap CIs over episodes. `expert` is the "
             "Liapunov law in closed loop (per RK4 stage, the paper's integration); `expert-zoh` "
             "holds it over each env step, as a policy does.", "",
             "| policy | env | success | collision | violation (any) | trap | timeout | time to target "
             "| path ratio | min clearance | dL/dt>0 share | per-seed success | steps | train s/run |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        seeds = ", ".join(f"{s:.2f}" for s in r.get("success_rate_per_seed", []))
        wall = [w for w in r.get("train_wall_time_s", []) if w is not None]
        lines.append(
            f"| {r['policy']} | {r['env']} | {_fmt(r['success_rate'], r['success_rate_ci'], 2)} | "
            f"{_fmt(r['collision_rate'], r['collision_rate_ci'], 2)} | "
            f"{_fmt(r['violation_rate'], r['violation_rate_ci'], 2)}{_types(r)} | "
            f"{_fmt(r['trap_rate'], r['trap_rate_ci'], 2)} | "
            f"{_fmt(r['timeout_rate'], r['timeout_rate_ci'], 2)} | "
            f"{_fmt(r['time_to_target'], r['time_to_target_ci'], 1)} | "
            f"{_fmt(r['path_ratio'], r['path_ratio_ci'], 2)} | "
            f"{_fmt(r['min_clearance'], r['min_clearance_ci'], 3)} | "
            f"{_fmt(r['liapunov_increase_share'], r['liapunov_increase_share_ci'], 2)} | "
            f"{seeds or '–'} | {r.get('timesteps') or '–'} | "
            f"{(sum(wall) / len(wall)) if wall else 0:.0f} |")
    lines += ["", "Learning curves (EvalCallback on its own seeds, mean over seeds, 95 % CI):", ""]
    lines += [f"![{p}]({p})" for p in pngs]
    atomic_write(out / "benchmark.md", "\n".join(lines) + "\n")


def plot_curves(curves: dict, out: Path, envs: list[str], header: dict) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from findpath_env.render import figure_png

    from findpath_env.records import atomic_write_bytes

    names = []
    for env in envs:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        quantity = "success rate"
        for (policy, e), c in curves.items():
            if e != env or c is None:
                continue
            quantity = "success rate" if c["quantity"] == "successes" else "mean return"
            line, = ax.plot(c["timesteps"], c["mean"], label=policy)
            ax.fill_between(c["timesteps"], c["lo"], c["hi"], alpha=0.2, color=line.get_color())
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"EvalCallback {quantity}")
        ax.set_title(env, fontsize=10)
        ax.legend(fontsize=8)
        name = f"learning_curves_{env}.png"
        atomic_write_bytes(out / name, figure_png(fig, header, dpi=110))
        names.append(name)
    return names


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algos", default=",".join(POLICIES), help=f"comma list of {', '.join(POLICIES)}")
    parser.add_argument("--envs", default=",".join(ENVS), help="comma list of env ids")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 per policy and env")
    parser.add_argument("--timesteps", type=int, default=0, help="env steps per run (0: YAML n_timesteps)")
    parser.add_argument("--eval-episodes", type=int, default=500, help="held-out episodes per model")
    parser.add_argument("--eval-freq", type=int, default=20_000, help="EvalCallback period (env steps)")
    parser.add_argument("--callback-episodes", type=int, default=8, help="EvalCallback episodes")
    parser.add_argument("--save-freq", type=int, default=50_000, help="checkpoint period (env steps)")
    parser.add_argument("--jobs", type=int, default=2, help="training runs in parallel")
    parser.add_argument("--conf-file", default=None, help="hyperparameter YAML for every algorithm")
    parser.add_argument("--out", default="results", help="where benchmark.json/.md and models/ go")
    parser.add_argument("--runs-dir", default=None, help="training runs (default <out>/../runs/benchmark)")


def run(args: argparse.Namespace) -> int:
    from agents.envs import check_env_id
    from findpath_env.records import atomic_write, provenance

    args.algos = _split(args.algos, POLICIES, "policy")
    args.envs = [e.strip() for e in args.envs.split(",") if e.strip()]
    for env in args.envs:
        check_env_id(env)
    for flag, value, minimum in (("--seeds", args.seeds, 1), ("--eval-episodes", args.eval_episodes, 1),
                                 ("--jobs", args.jobs, 1), ("--timesteps", args.timesteps, 0)):
        at_least(value, minimum, flag)
    out = output_dir(args.out)
    runs = Path(args.runs_dir) if args.runs_dir else out.parent / "runs" / "benchmark"
    output_dir(out / "models")
    output_dir(runs, "--runs-dir")
    start = time.perf_counter()
    runs_list = [Run(p, e, s) for e in args.envs for p in args.algos for s in range(args.seeds)]
    train_all(runs_list, runs, args)
    rows, curves = report_rows(runs_list, runs, out, args)
    command = "findpath benchmark " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    header = provenance(command)
    budget = {"timesteps": args.timesteps, "seeds": args.seeds, "eval_episodes": args.eval_episodes,
              "heldout_seed": HELDOUT_SEED, "wall_time_s": time.perf_counter() - start}
    pngs = plot_curves(curves, out, args.envs, header)
    atomic_write(out / "benchmark.json", json.dumps(
        {"provenance": header, "budget": budget, "rows": rows,
         "learning_curves": {f"{p}/{e}": c for (p, e), c in curves.items()}}, indent=1))
    write_markdown(rows, out, header, budget, pngs)
    print(f"benchmark: {len(rows)} rows -> {out / 'benchmark.json'}, {out / 'benchmark.md'}")
    return 0
