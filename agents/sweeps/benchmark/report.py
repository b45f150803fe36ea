"""The benchmark's rows: each policy's held-out metrics pooled over its seeds (95 % bootstrap
CIs), the expert's rows on the same episodes, the committed model of each row (the seed with the
best EvalCallback evaluation) and its own metrics; the rliable aggregate next to the report.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from agents.aggregate import missing_dependency, read_benchmark, write_aggregate
from agents.metrics import EpisodeTable, summarize
from agents.sweeps.benchmark.curves import learning_curve
from agents.sweeps.benchmark.heldout import HELDOUT_SEED, MODEL_METRICS, evaluated
from agents.sweeps.benchmark.runs import Run, model_file, protocol, read_yaml, suffix, tier_slug
from agents.training.sb3_kwargs import updates_per_transition
from agents.training.selection import best_evaluation
from agents.user_input import UserError
from findpath_env.records import atomic_path


#: metrics copied into each row (value and ``_ci``)
ROW_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
               "time_to_target", "path_ratio", "min_clearance", "control_effort",
               "liapunov_increase_share", "return")


def _best_dir(run_dirs: list[Path]) -> Path:
    """The seed whose EvalCallback (not held-out) evaluations reached the best success rate, ties
    broken by mean reward (:func:`agents.training.selection.best_evaluation`, the order each run's
    ``best_model.zip`` was chosen by); the first seed if no run has evaluations (BC, DAgger:
    nothing but the held-out episodes would rank them, and those are not for choosing)."""
    def best(d: Path) -> tuple[float, float]:
        log = d / "evaluations.npz"
        if not log.exists():
            return (-np.inf, -np.inf)
        with np.load(log) as data:
            found = best_evaluation(data)
        return (-np.inf, -np.inf) if found is None else found[1]
    return max(run_dirs, key=best)


def _row(policy: str, env: str, tier: str, summary: dict, seeds: list[int],
         extra: dict[str, Any]) -> dict:
    row: dict[str, Any] = {"policy": policy, "env": env, "tier": tier, "seeds": seeds,
                           "episodes": summary["episodes"]}
    for m in ROW_METRICS:
        row[m], row[f"{m}_ci"] = summary[m], summary[f"{m}_ci"]
    row["violation_rate_by_type"] = summary["violation_rate_by_type"]
    row.update(extra)
    return row


def report_rows(runs_list: list[Run], runs: Path, out: Path, args) -> tuple[list[dict], dict]:
    """Evaluate everything (cached) and build the rows and learning curves: per env, the
    expert's rows on each scored tier (``--score-tiers``, default the training tiers), then each
    policy trained on each tier scored on each scored tier (default: the tier it was trained on)."""
    rows, curves = [], {}
    env_kwargs = getattr(args, "env_kwargs", None)
    score_tiers = getattr(args, "score_tiers", None)
    for env in args.envs:
        for tier in score_tiers or args.tiers:
            for expert in ("expert", "expert-zoh"):
                summary, _ = evaluated(runs / expert / env / tier_slug(tier), expert, env, tier,
                                       args.eval_episodes, HELDOUT_SEED, env_kwargs)
                rows.append(_row(expert, env, tier, summary, [], {"model": None}))
        for tier in args.tiers:
            for policy in args.algos:
                group = [r for r in runs_list if (r.policy, r.env, r.tier) == (policy, env, tier)]
                for scored in score_tiers or [tier]:
                    rows.append(_policy_row(group, runs, out, args.eval_episodes, env_kwargs,
                                            scored))
                curves[(policy, env, tier)] = learning_curve([r.dir(runs) for r in group])
    return rows, curves


def run_updates(run: Run, cfg: dict) -> float | None:
    """Gradient steps per transition of a trained run (its ``config.yml``), None for BC and
    DAgger (no env steps) and for a config without hyperparameters."""
    if not run.steps_sized or not cfg.get("hyperparams"):
        return None
    # bc-ppo's config.yml is its PPO run's (algo: ppo)
    return updates_per_transition(cfg.get("algo", run.algo), cfg["hyperparams"],
                                  int(cfg.get("n_envs") or 1))


def _policy_row(group: list[Run], runs: Path, out: Path, episodes: int,
                env_kwargs: dict | None = None, scored: str | None = None) -> dict:
    """The row of one policy on one env and tier: held-out metrics pooled over its seeds, on the
    tier it was trained on or on ``scored`` (then the row's ``trained_on`` names the former)."""
    first = group[0]
    scored = scored or first.tier
    other = tier_slug(scored) if scored != first.tier else None
    dirs = [r.dir(runs) for r in group]
    protocols = [protocol(d) for d in dirs]
    if any(p != protocols[0] for p in protocols):
        odd = next(d for d, p in zip(dirs, protocols) if p != protocols[0])
        raise UserError(f"the runs of {first.policy} on {first.env} ({first.tier}) were trained "
                        f"differently: {dirs[0]} with {protocols[0]}, {odd} with "
                        f"{protocols[dirs.index(odd)]}; a row pools one protocol")
    heldout = [evaluated(d, str(model_file(d)), first.env, scored, episodes, HELDOUT_SEED,
                         env_kwargs, other) for d in dirs]
    pooled = summarize(EpisodeTable.concatenate([t for _, t in heldout]), seed=0)
    best = _best_dir(dirs)
    best_summary = heldout[dirs.index(best)][0]
    model = out / "models" / f"{first.policy}_{suffix(first.env, first.tier)}.zip"
    with atomic_path(model) as tmp:
        shutil.copyfile(model_file(best), tmp)
    wall = [json.loads((d / "wall_time.json").read_text())["seconds"]
            if (d / "wall_time.json").exists() else None for d in dirs]
    cfg = read_yaml(dirs[0] / "config.yml")
    return _row(first.policy, first.env, scored, pooled, [r.seed for r in group], {
        **({"trained_on": first.tier} if other else {}),
        "success_rate_per_seed": [s["success_rate"] for s, _ in heldout],
        "model": str(model), "model_seed": group[dirs.index(best)].seed,
        "model_metrics": {m: best_summary[m] for m in MODEL_METRICS},
        "timesteps": cfg.get("n_timesteps"), "n_envs": cfg.get("n_envs"),
        "updates_per_transition": run_updates(first, cfg),
        "callback": {"eval_freq": protocols[0]["eval_freq"],
                     "eval_episodes": protocols[0]["eval_episodes"]},
        "train_wall_time_s": wall,
    })


def write_aggregate_report(out: Path, command: str) -> None:
    """``aggregate.json``/``.md``/``.png`` of ``out / "benchmark.json"`` next to it
    (:mod:`agents.aggregate`, rliable); without rliable (the 'sweep' extra) a note says how to
    get them."""
    missing = missing_dependency()
    if missing:
        print(f"benchmark: no aggregate.* ({missing} is missing: pip install 'findpath[sweep]')")
        return

    path = out / "benchmark.json"  # aggregated as the file holds it, as the standalone entry does
    write_aggregate(read_benchmark(json.loads(path.read_text()), str(path)), out, command)
    print(f"benchmark: rliable aggregate -> {out / 'aggregate.json'}, {out / 'aggregate.md'}, "
          f"{out / 'aggregate.png'}")
