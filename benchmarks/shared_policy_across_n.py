"""A shared per-object policy against the expert at every number of objects N = 2..8.

    OMP_NUM_THREADS=1 python benchmarks/shared_policy_across_n.py \
        --runs results/shared_policy/seeds [--episodes 500] [--dim 2] [--cache runs/across_n]

Every seed's ``best_model.zip`` under ``--runs`` (``seed<k>/`` with its ``config.yml``, trained
by ``findpath benchmark --conf-file configs/hyperparams/ppo_shared.yml``: one policy for every
object, its input a set of the others, trained at N <= 4; :mod:`agents.shared_policy`; the
committed seeds are ``results/shared_policy/seeds/``) is scored at each N on
``--episodes`` held-out episodes (reset seeds from the benchmark's held-out seed: disjoint from
the training and EvalCallback seeds), beside the closed-loop expert (the Liapunov law in every
RK4 stage) on the same episodes. Rates pooled over seeds with 95 % bootstrap CIs over episodes,
and the per-seed success rates. Each evaluation is cached next to its model
(``--cache``/``seed<k>/heldout_<episodes>_<seed>_num_objects=N.npz``), so an interrupted run
continues. Writes
``results/shared_policy_across_n.{json,md,png}`` atomically (command, commit, machine).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

import findpath_env  # noqa: F401  (registers the envs)
from agents.metrics import EpisodeTable, summarize
from agents.sweeps.benchmark.heldout import HELDOUT_SEED, evaluated
from findpath_env.records import atomic_path, atomic_write, footer, provenance

RESULTS = Path(__file__).resolve().parents[1] / "results"
ENV = "FindPathNPoint-v0"
RATES = ("success_rate", "trap_rate", "violation_rate", "timeout_rate")


def cell(policies: dict[str, Path], n: int, dim: int, episodes: int) -> dict:
    """Pooled summary (and per-seed success) of ``policies`` (``{policy: cache folder}``: a
    model file or ``expert``) at ``n`` objects."""
    options = {"num_objects": n, **({"dim": dim} if dim != 2 else {})}
    tables, per_seed = [], []
    for policy, cache in policies.items():
        cache.mkdir(parents=True, exist_ok=True)
        summary, table = evaluated(cache, policy, ENV, "random", episodes, HELDOUT_SEED, options)
        tables.append(table)
        per_seed.append(summary["success_rate"])
    pooled = summarize(EpisodeTable.concatenate(tables), seed=0)
    return {**{k: pooled[k] for k in RATES}, **{f"{k}_ci": pooled[f"{k}_ci"] for k in RATES},
            "violation_rate_by_type": pooled["violation_rate_by_type"],
            "success_rate_per_seed": per_seed, "episodes": pooled["episodes"]}


def figure(rows: list[dict], path: Path, header: dict, trained: list[int]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, rate, label in ((axes[0], "success_rate", "success"), (axes[1], "trap_rate", "trap")):
        for who, colour in (("expert", "tab:gray"), ("shared", "tab:blue")):
            ns = [r["num_objects"] for r in rows]
            v = np.array([r[who][rate] for r in rows])
            lo = np.array([r[who][f"{rate}_ci"][0] for r in rows])
            hi = np.array([r[who][f"{rate}_ci"][1] for r in rows])
            ax.plot(ns, v, "o-", color=colour,
                    label="expert (closed loop)" if who == "expert" else "shared residual policy")
            ax.fill_between(ns, lo, hi, color=colour, alpha=0.25)
        if trained:
            ax.axvspan(min(trained) - 0.5, max(trained) + 0.5, color="tab:green", alpha=0.08,
                       label="trained at")
        ax.set_xticks([r["num_objects"] for r in rows])
        ax.set_xlabel("objects N")
        ax.set_ylabel(f"{label} rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle("One policy for every object vs the expert, N = 2..8", fontsize=10)
    fig.text(0.5, -0.02, footer(header), ha="center", va="top", fontsize=6)
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, dpi=120, format="png", bbox_inches="tight")
    plt.close(fig)


def _fmt(row: dict, rate: str) -> str:
    lo, hi = row[f"{rate}_ci"]
    return f"{row[rate]:.3f} [{lo:.3f}, {hi:.3f}]"


def markdown(rows: list[dict], header: dict, args, trained: str) -> str:
    lines = ["# One policy for every object, against the expert at every N", "", header["markdown"], "",
             f"Models: the `best_model.zip` of each seed under `{args.runs}` ({len(rows[0]['seeds'])} "
             f"seeds: {', '.join(map(str, rows[0]['seeds']))}), trained on {trained} (the EvalCallback "
             f"chose each checkpoint on its own episodes). {args.episodes} held-out episodes per model "
             f"and N (reset seeds from {HELDOUT_SEED}), the expert on the same episodes; rates pooled "
             "over seeds, 95 % bootstrap CIs over episodes. Expert: the Liapunov law in every RK4 "
             "stage (closed loop). Trap: an object slower than 0.05 for 3 time units outside its "
             "target.", "",
             "| N | expert success | shared success | per-seed success | expert trap | shared trap "
             "| expert violation | shared violation | expert timeout | shared timeout |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        e, s = r["expert"], r["shared"]
        seeds = ", ".join(f"{v:.2f}" for v in s["success_rate_per_seed"])
        lines.append(f"| {r['num_objects']} | {_fmt(e, 'success_rate')} | {_fmt(s, 'success_rate')} | "
                     f"{seeds} | {_fmt(e, 'trap_rate')} | {_fmt(s, 'trap_rate')} | "
                     f"{_fmt(e, 'violation_rate')} | {_fmt(s, 'violation_rate')} | "
                     f"{_fmt(e, 'timeout_rate')} | {_fmt(s, 'timeout_rate')} |")
    lines += ["", "![success and trap rate against N](shared_policy_across_n.png)", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=Path, required=True,
                        help="folder of seed<k>/ runs of the shared policy")
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--objects", default="2,3,4,5,6,7,8")
    parser.add_argument("--dim", type=int, default=2, choices=(2, 3))
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--cache", type=Path, default=Path("runs/across_n"),
                        help="where the evaluations are cached (one folder per seed)")
    args = parser.parse_args(argv)
    dirs = sorted((d for d in args.runs.glob("seed*") if (d / "best_model.zip").exists()),
                  key=lambda d: int(d.name[4:]))
    if not dirs:
        parser.error(f"--runs {args.runs}: no seed*/best_model.zip")
    objects = [int(n) for n in args.objects.split(",")]
    config = yaml.safe_load((dirs[0] / "config.yml").read_text())
    shared = (config.get("hyperparams") or {}).get("shared_policy") or {}
    objects_trained = list(shared.get("objects", [])) if isinstance(shared, dict) else []
    trained = f"N = {', '.join(map(str, objects_trained))}" if objects_trained else "its N"
    header = provenance("python benchmarks/shared_policy_across_n.py " + " ".join(sys.argv[1:]))
    models = {str(d / "best_model.zip"): args.cache / d.name for d in dirs}
    rows = []
    for n in tqdm(objects, desc="N", unit="N"):
        rows.append({"num_objects": n, "seeds": [int(d.name[4:]) for d in dirs],
                     "expert": cell({"expert": args.cache / "expert"}, n, args.dim, args.episodes),
                     "shared": cell(models, n, args.dim, args.episodes)})
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.out / "shared_policy_across_n"
    atomic_write(stem.with_suffix(".json"), json.dumps(
        {"provenance": header, "runs": str(args.runs), "episodes": args.episodes,
         "heldout_seed": HELDOUT_SEED, "dim": args.dim, "rows": rows}, indent=1))
    figure(rows, stem.with_suffix(".png"), header, objects_trained)
    atomic_write(stem.with_suffix(".md"), markdown(rows, header, args, trained))
    print(f"wrote {stem}.json, .md, .png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
