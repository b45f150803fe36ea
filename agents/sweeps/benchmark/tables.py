"""``benchmark.md``: the table of rows (rates and means with their CIs, violation types, per-seed
success, budgets, wall times) under the provenance header, and the learning-curve figures.
"""

from __future__ import annotations

from pathlib import Path

from agents.sweeps.benchmark.heldout import HELDOUT_SEED
from findpath_env.records import atomic_write


def _fmt(v, ci, digits=3) -> str:
    if v is None:
        return "–"
    return f"{v:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _types(row: dict) -> str:
    """`` (extension 0.40, links 0.10)``: the violation types of a row, most frequent first."""
    types = sorted(row["violation_rate_by_type"].items(), key=lambda kv: -kv[1])
    return f" ({', '.join(f'{k} {v:.2f}' for k, v in types)})" if types else ""


def updates_cell(value: float | None) -> str:
    """Gradient steps per transition as a report cell: ``1``, ``1/8``, ``0.0195``; ``–`` if none."""
    if value is None:
        return "–"
    inverse = 1.0 / value if value > 0 else 0.0
    if value < 1 and abs(inverse - round(inverse)) < 1e-9:
        return f"1/{round(inverse)}"
    return f"{value:.3g}"


def scored_on(budget: dict) -> str:
    """``, every run scored on random, random-hard`` when ``--score-tiers`` was given, and the
    env options of ``--env-kwargs``."""
    tiers, options = budget.get("score_tiers"), budget.get("env_kwargs")
    return ((f", every run scored on {', '.join(tiers)}" if tiers else "")
            + (", env options " + " ".join(f"`{k}={v}`" for k, v in sorted(options.items()))
               if options else ""))


def tier_cell(row: dict) -> str:
    """``random-hard`` or, for a policy scored on another tier than its own,
    ``random-hard (trained on random-mix)``."""
    trained = row.get("trained_on")
    return f"{row['tier']} (trained on {trained})" if trained else row["tier"]


def write_markdown(rows: list[dict], out: Path, header: dict, budget: dict, pngs: list[str]) -> None:
    lines = ["# RL baselines against the Liapunov expert", "", header["markdown"], "",
             f"Budget: {budget['timesteps']} env steps per run (0: the YAML's n_timesteps), "
             f"seeds {budget['seeds']}, {budget['eval_episodes']} held-out episodes per model "
             f"(reset seeds from {HELDOUT_SEED}), tiers {', '.join(budget['tiers'])} (the env's "
             f"scenario){scored_on(budget)}, {budget['trials']} Ray Tune trials, sweep wall time "
             f"{budget['wall_time_s']:.0f} s (this invocation). "
             "Rates and means pooled over seeds, 95 % bootstrap CIs over episodes. `expert` is the "
             "Liapunov law in closed loop (per RK4 stage, the paper's integration); `expert-zoh` "
             "holds it over each env step, as a policy does."
             + (f" Hyperparameters: `{budget['conf_file']}` for every trained row, not the "
                "packaged `configs/hyperparams/<algo>.yml`." if budget.get("conf_file") else ""), "",
             "| policy | env | tier | success | collision | violation (any) | trap | timeout | time to target "
             "| path ratio | min clearance | dL/dt>0 share | per-seed success | steps "
             "| updates/transition | train s/run |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        seeds = ", ".join(f"{s:.2f}" for s in r.get("success_rate_per_seed", []))
        wall = [w for w in r.get("train_wall_time_s", []) if w is not None]
        lines.append(
            f"| {r['policy']} | {r['env']} | {tier_cell(r)} | {_fmt(r['success_rate'], r['success_rate_ci'], 2)} | "
            f"{_fmt(r['collision_rate'], r['collision_rate_ci'], 2)} | "
            f"{_fmt(r['violation_rate'], r['violation_rate_ci'], 2)}{_types(r)} | "
            f"{_fmt(r['trap_rate'], r['trap_rate_ci'], 2)} | "
            f"{_fmt(r['timeout_rate'], r['timeout_rate_ci'], 2)} | "
            f"{_fmt(r['time_to_target'], r['time_to_target_ci'], 1)} | "
            f"{_fmt(r['path_ratio'], r['path_ratio_ci'], 2)} | "
            f"{_fmt(r['min_clearance'], r['min_clearance_ci'], 3)} | "
            f"{_fmt(r['liapunov_increase_share'], r['liapunov_increase_share_ci'], 2)} | "
            f"{seeds or '–'} | {r.get('timesteps') or '–'} | "
            f"{updates_cell(r.get('updates_per_transition'))} | "
            f"{(sum(wall) / len(wall)) if wall else 0:.0f} |")
    lines += ["", "Learning curves (EvalCallback on its own seeds, mean over seeds, 95 % CI):", ""]
    lines += [f"![{p}]({p})" for p in pngs]
    atomic_write(out / "benchmark.md", "\n".join(lines) + "\n")
