"""Aggregate the benchmark's per-seed held-out scores the rliable way (Agarwal et al. 2021).

    python -m agents.aggregate results/benchmark.json [more/benchmark.json ...] --out results/aggregate

(``findpath benchmark`` writes the same ``aggregate.json``/``.md``/``.png`` next to its
``benchmark.json``.)

* **Runs and tasks.** A *task* is one (env, tier); a *run* is one training seed of a policy on a
  task; its score is its best model's success rate on the held-out episodes
  (``success_rate_per_seed`` of a ``benchmark.json`` row). Rows without seeds (``expert``,
  ``expert-zoh``) are the reference, not policies.
* **Hyperparameter variants.** Rows of a benchmark trained with its own ``--conf-file`` (the
  ``conf_file`` of its ``budget``) are another policy than the packaged one of the same name:
  they are labelled ``<policy>@<file stem>`` (``residual-ppo@ppo_steered``).
* **Env options.** A report run with ``--env-kwargs`` is on other tasks than the env's
  default: its env is labelled ``FindPathNPoint-v0[dim=3,num_objects=4]``.
* **Scored on another tier.** A row of a run trained on one tier and scored on another
  (``findpath benchmark --score-tiers``; its ``trained_on``) is labelled
  ``<policy>[<training tier>]`` (``residual-ppo[random-mix]``) on the scored tier's task.
* **Two scores.** ``success``: the success rate itself (1 = every held-out episode solved, so the
  optimality gap is the shortfall from perfect). ``expert-normalised``: success divided by the
  closed-loop expert's success on the same task and the same held-out episodes, so 1 is the
  expert's level, above 1 beats it (the hard tiers), and the optimality gap is the shortfall from
  the expert. Tasks where the expert never succeeds have no normalised score (listed as skipped).
* **Metrics** of each policy over its tasks, with rliable's definitions (``rliable.metrics``, on
  the ``(runs, tasks)`` matrix): IQM (mean of the middle 50 % of all runs), mean and median of
  the task means, optimality gap (mean shortfall below 1), and the performance profile (fraction
  of runs scoring above tau, for tau on a grid). Aggregated over every task and, separately,
  over each tier.
* **CIs**: 95 % percentile intervals of the stratified bootstrap (each task's runs resampled
  independently, rliable's ``StratifiedBootstrap``), ``--reps`` resamples from a fresh
  ``numpy.random.default_rng(--seed)`` per policy and score, so a policy's numbers do not depend
  on which other policies are in the report. The resampling is ``scipy.stats.bootstrap`` with one
  sample per task: ``rliable.library`` (1.2.0, the newest) cannot be imported or run with the
  pinned stack (it imports ``arch``, which under pandas 3 fails at import before arch 8, and from
  arch 8 on no longer takes the ``random_state`` rliable passes).
* **What is left out, and said so**: a policy's runs on a task with fewer than 2 seeds (a CI over
  one run means nothing; its value is still listed); seeds a policy lacks on some of its tasks
  (the matrix keeps the seeds common to all of them, the rest are listed as dropped).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from agents.user_input import UserError, at_least, output_dir

#: policies whose rows are the reference (evaluated once, no training seeds)
REFERENCES = ("expert", "expert-zoh")
#: the reference the expert-normalised score divides by
NORMALISER = "expert"
SCORES = ("success", "expert-normalised")
METRICS = ("IQM", "median", "mean", "optimality gap")
#: performance-profile thresholds per score unit: 0 to the top of the scale in 1/100 steps
PROFILE_POINTS = 101
ALL_TASKS = "all tasks"
#: bootstrap resamples (rliable's examples use 2000; a full benchmark takes seconds) and seed
DEFAULT_REPS = 2000
DEFAULT_SEED = 0


@dataclass(frozen=True)
class PolicyRuns:
    """One policy's held-out scores on one task: ``scores[i]`` is seed ``seeds[i]``'s."""
    policy: str
    env: str
    tier: str
    seeds: tuple[int, ...]
    scores: tuple[float, ...]
    source: str

    @property
    def task(self) -> str:
        return f"{self.env}/{self.tier}"


@dataclass
class Inputs:
    """What the benchmark files hold: runs, the reference success per task, learning curves."""
    runs: list[PolicyRuns] = field(default_factory=list)
    reference: dict[str, dict[str, float]] = field(default_factory=dict)  # task -> policy -> success
    curves: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    sources: list[dict[str, Any]] = field(default_factory=list)


def missing_dependency() -> str | None:
    """The module of the 'sweep' extra the aggregate needs and cannot import (``rliable``, or the
    ``scipy`` it brings), None when both import."""
    for name in ("rliable", "scipy"):
        try:
            __import__(name)
        except ImportError:
            return name
    return None


# ---------------------------------------------------------------------- labels
def env_label(env: str, budget: Any) -> str:
    """The env of a report's rows as a task names it: ``FindPathNPoint-v0``, or with the
    report's ``--env-kwargs`` (its ``budget``) ``FindPathNPoint-v0[dim=3,num_objects=4]``: one
    env id with other options is another task."""
    options = budget.get("env_kwargs") if isinstance(budget, dict) else None
    if not options:
        return env
    return f"{env}[{','.join(f'{k}={v}' for k, v in sorted(options.items()))}]"


def policy_label(policy: str, budget: Any, row: dict) -> str:
    """A trained row's policy as the aggregate and leaderboard name it: ``residual-ppo``, with
    ``@<file stem>`` for a report trained with its own ``--conf-file`` and ``[<tier>]`` for a
    row scored on another tier than its training one (``trained_on``)."""
    conf = budget.get("conf_file") if isinstance(budget, dict) else None
    trained_on = row.get("trained_on")
    return (policy + (f"@{Path(str(conf)).stem}" if conf else "")
            + (f"[{trained_on}]" if trained_on else ""))


# ---------------------------------------------------------------------- reading
def _field(row: dict, key: str, where: str) -> Any:
    if key not in row:
        raise UserError(f"{where}: no {key!r}")
    return row[key]


def _rate(value: Any, what: str) -> float:
    """``value`` as a success rate, a :class:`UserError` naming ``what`` unless it is in [0, 1]."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise UserError(f"{what} must be success rates in [0, 1], got {value!r}")
    return float(value)


def read_benchmark(doc: Any, source: str, into: Inputs | None = None) -> Inputs:
    """Add the rows of one ``benchmark.json`` document (``doc``, its parsed JSON) to ``into``.
    A :class:`UserError` naming the file, the row and the field for anything malformed."""
    inputs = into if into is not None else Inputs()
    if not isinstance(doc, dict) or not isinstance(doc.get("rows"), list):
        raise UserError(f"{source}: no 'rows' list (not a benchmark.json of findpath benchmark)")
    inputs.sources.append({"file": source, "provenance": doc.get("provenance")})
    seen = {(r.policy, r.task): r.source for r in inputs.runs}
    budget = doc.get("budget")
    for i, row in enumerate(doc["rows"]):
        where = f"{source}: rows[{i}]"
        if not isinstance(row, dict):
            raise UserError(f"{where} is not an object")
        policy, env_id, tier = (str(_field(row, k, where)) for k in ("policy", "env", "tier"))
        where += f" ({policy} {env_id} {tier})"
        env = env_label(env_id, budget)
        task = f"{env}/{tier}"
        seeds = _field(row, "seeds", where)
        if policy in REFERENCES:
            success = _rate(_field(row, "success_rate", where), f"{where}: 'success_rate'")
            known = inputs.reference.setdefault(task, {})
            if policy in known:
                if known[policy] != success:
                    inputs.notes.append(f"{policy} on {task}: {source} has success {success}, "
                                        f"kept the first file's {known[policy]}")
                continue
            known[policy] = success
            continue
        per_seed = _field(row, "success_rate_per_seed", where)
        if not isinstance(seeds, list) or not isinstance(per_seed, list) or len(seeds) != len(per_seed):
            raise UserError(f"{where}: 'success_rate_per_seed' must be a list with one value per "
                            f"entry of 'seeds' ({seeds!r})")
        values = [_rate(v, f"{where}: 'success_rate_per_seed'") for v in per_seed]
        trained, trained_on = policy, row.get("trained_on")
        policy = policy_label(policy, budget, row)
        if (policy, task) in seen:
            raise UserError(f"{where}: {policy} on {task} is also in {seen[(policy, task)]}; "
                            "aggregate each run once")
        seen[(policy, task)] = source
        inputs.runs.append(PolicyRuns(policy, env, tier, tuple(int(s) for s in seeds),
                                      tuple(values), source))
        curve = (doc.get("learning_curves") or {}).get(f"{trained}/{env}/{trained_on or tier}")
        if curve is not None:
            inputs.curves[f"{policy}/{task}"] = {**curve, "source": source}
    return inputs


def read_files(paths: Sequence[str | Path]) -> Inputs:
    """Every row of the ``benchmark.json`` files ``paths`` (one error line for a bad file)."""
    inputs = Inputs()
    for path in paths:
        try:
            doc = json.loads(Path(path).read_text())
        except OSError as exc:
            raise UserError(f"{path}: cannot read it ({exc.strerror})") from None
        except json.JSONDecodeError as exc:
            raise UserError(f"{path}: not JSON ({exc.msg}, line {exc.lineno})") from None
        read_benchmark(doc, str(path), inputs)
    if not inputs.runs:
        raise UserError(f"{', '.join(map(str, paths))}: no policy rows with per-seed scores")
    return inputs


# ---------------------------------------------------------------------- the statistics
def score_matrix(runs: list[PolicyRuns], normaliser: dict[str, float] | None
                 ) -> tuple[np.ndarray, list[str], list[int], list[str]]:
    """One policy's ``(runs, tasks)`` score matrix over the seeds common to all its tasks with at
    least 2 seeds, divided by ``normaliser[task]`` if given (tasks without a positive normaliser
    skipped). Returns the matrix, its tasks, its seeds and what was left out."""
    left_out = []
    usable = []
    for r in runs:
        if len(r.seeds) < 2:
            left_out.append(f"{r.task}: {len(r.seeds)} seed (no CI over one run)")
        elif normaliser is not None and not normaliser.get(r.task, 0.0) > 0.0:
            left_out.append(f"{r.task}: the {NORMALISER}'s success is "
                            f"{normaliser.get(r.task, 'not in the inputs')}, nothing to normalise by")
        else:
            usable.append(r)
    if not usable:
        return np.zeros((0, 0)), [], [], left_out
    common = sorted(set.intersection(*(set(r.seeds) for r in usable)))
    for r in usable:
        extra = sorted(set(r.seeds) - set(common))
        if extra:
            left_out.append(f"{r.task}: seeds {extra} (not run on all of this policy's tasks)")
    if len(common) < 2:
        left_out += [f"{r.task}: fewer than 2 seeds in common with the policy's other tasks"
                     for r in usable]
        return np.zeros((0, 0)), [], [], left_out
    columns = []
    for r in usable:
        by_seed = dict(zip(r.seeds, r.scores))
        scale = normaliser[r.task] if normaliser is not None else 1.0
        columns.append([by_seed[s] / scale for s in common])
    return np.array(columns).T, [r.task for r in usable], common, left_out


def point_estimates(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """:data:`METRICS` then the performance profile at ``taus`` of the ``(runs, tasks)`` matrix
    ``scores``, computed by ``rliable.metrics`` (the profile is rliable's
    ``run_score_deviation``: the fraction of all runs scoring above tau)."""
    from rliable import metrics

    return np.concatenate([[metrics.aggregate_iqm(scores), metrics.aggregate_median(scores),
                            metrics.aggregate_mean(scores),
                            metrics.aggregate_optimality_gap(scores, gamma=1.0)],
                           (scores.reshape(-1, 1) > taus).mean(axis=0)])


def batched_estimates(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """:func:`point_estimates` of a batch of matrices ``(..., runs, tasks)`` at once:
    ``(4 + len(taus), ...)``, rliable's definitions written on a leading batch (what the
    bootstrap's resamples need; tests hold it equal to :func:`point_estimates`)."""
    from scipy import stats

    flat = scores.reshape(*scores.shape[:-2], -1)
    task_means = scores.mean(axis=-2)
    profile = (flat[..., None] > taus).mean(axis=-2)
    return np.concatenate([np.stack([stats.trim_mean(flat, 0.25, axis=-1),
                                     np.median(task_means, axis=-1), task_means.mean(axis=-1),
                                     1.0 - np.minimum(flat, 1.0).mean(axis=-1)]),
                           np.moveaxis(profile, -1, 0)])


def interval_estimates(scores: np.ndarray, taus: np.ndarray, reps: int, seed: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Point estimates ``(4 + len(taus),)`` (:data:`METRICS` then the performance profile) of the
    ``(runs, tasks)`` matrix ``scores`` and their 95 % stratified-bootstrap intervals
    ``(2, 4 + len(taus))``: ``reps`` resamples of each task's runs, independently per task."""
    from scipy import stats

    columns = tuple(scores[:, j] for j in range(scores.shape[1]))

    def statistic(*resampled: np.ndarray, axis: int = -1) -> np.ndarray:
        return batched_estimates(np.stack(resampled, axis=-1), taus)

    result = stats.bootstrap(columns, statistic, n_resamples=reps, vectorized=True,
                             paired=False, confidence_level=0.95, method="percentile",
                             rng=np.random.default_rng(seed))
    return point_estimates(scores, taus), np.array([result.confidence_interval.low,
                                                    result.confidence_interval.high])


def profile_taus(score: str, inputs: Inputs) -> np.ndarray:
    """Thresholds of the performance profile: 0 to 1 for success, 0 to the largest normalised
    score (at least 1) for the expert-normalised one."""
    top = 1.0
    if score != "success":
        for r in inputs.runs:
            norm = inputs.reference.get(r.task, {}).get(NORMALISER, 0.0)
            if norm > 0:
                top = max(top, max(r.scores) / norm)
    return np.linspace(0.0, top, PROFILE_POINTS)


def aggregate(inputs: Inputs, reps: int = DEFAULT_REPS, seed: int = DEFAULT_SEED) -> dict[str, Any]:
    """Every policy's metrics with CIs, per score and task group (all tasks, then each tier)."""
    at_least(reps, 100, "--reps")
    groups = [ALL_TASKS] + sorted({r.tier for r in inputs.runs})
    policies = list(dict.fromkeys(r.policy for r in inputs.runs))
    normaliser = {task: ref[NORMALISER] for task, ref in inputs.reference.items() if NORMALISER in ref}
    out: dict[str, Any] = {}
    for score in SCORES:
        taus = profile_taus(score, inputs)
        out[score] = {"taus": taus.tolist(), "groups": {}}
        for group in groups:
            entries = {}
            for policy in policies:
                runs = [r for r in inputs.runs if r.policy == policy
                        and (group == ALL_TASKS or r.tier == group)]
                if not runs:
                    continue
                matrix, tasks, seeds, left_out = score_matrix(
                    runs, normaliser if score != "success" else None)
                entry: dict[str, Any] = {"tasks": tasks, "seeds": seeds, "left_out": left_out,
                                         "scores": matrix.T.tolist()}
                if tasks:
                    point, ci = interval_estimates(matrix, taus, reps, seed)
                    n = len(METRICS)
                    entry.update({m: point[i] for i, m in enumerate(METRICS)})
                    entry.update({f"{m}_ci": ci[:, i].tolist() for i, m in enumerate(METRICS)})
                    entry["profile"] = point[n:].tolist()
                    entry["profile_ci"] = ci[:, n:].tolist()
                entries[policy] = entry
            out[score]["groups"][group] = entries
    return out


# ---------------------------------------------------------------------- writing
def _cell(entry: dict, metric: str) -> str:
    if metric not in entry:
        return "–"
    lo, hi = entry[f"{metric}_ci"]
    return f"{entry[metric]:.3f} [{lo:.3f}, {hi:.3f}]"


def write_markdown(result: dict, inputs: Inputs, header: dict, path: Path, png: str,
                   reps: int, seed: int) -> None:
    from findpath_env.records import atomic_write

    lines = ["# Benchmark aggregate (rliable: IQM, optimality gap, stratified bootstrap CIs)", "",
             header["markdown"], "",
             "Inputs: " + ", ".join(f"`{s['file']}`" for s in inputs.sources) + ". "
             "A run is one training seed of a policy on a task (env/tier); its score is its best "
             "model's held-out success rate. `success` is that rate (optimality gap: shortfall "
             f"from 1); `expert-normalised` divides it by the closed-loop `{NORMALISER}`'s "
             "success on the same task and episodes (1 = the expert's level). IQM, median and "
             "mean of the task means and optimality gap as in rliable, 95 % percentile CIs of the "
             f"stratified bootstrap over runs within tasks ({reps} resamples, seed {seed}). "
             "Policies are aggregated over the tasks they were run on (column `tasks`).", "",
             f"![aggregate]({png})", ""]
    for score in SCORES:
        for group, entries in result[score]["groups"].items():
            lines += [f"## {score}, {group}", "",
                      "| policy | tasks | seeds | " + " | ".join(METRICS) + " |",
                      "|---|---|---|" + "---|" * len(METRICS)]
            for policy, e in entries.items():
                lines.append(f"| {policy} | {len(e['tasks'])} | {len(e['seeds'])} | "
                             + " | ".join(_cell(e, m) for m in METRICS) + " |")
            left = [f"- {p}: {note}" for p, e in entries.items() for note in e["left_out"]]
            if left:
                lines += ["", "Left out:", *left]
            lines.append("")
    lines += ["## Per-seed held-out success", "",
              "| policy | task | seeds | success per seed | expert | expert-zoh | file |",
              "|---|---|---|---|---|---|---|"]
    for r in inputs.runs:
        ref = inputs.reference.get(r.task, {})
        lines.append(f"| {r.policy} | {r.task} | {', '.join(map(str, r.seeds))} | "
                     f"{', '.join(f'{v:.3f}' for v in r.scores)} | "
                     + " | ".join(f"{ref[p]:.3f}" if p in ref else "–" for p in REFERENCES)
                     + f" | `{r.source}` |")
    lines += ["", "Learning curves with CIs across seeds: `learning_curves` in aggregate.json "
              "(copied from the inputs) and the inputs' learning_curves_*.png."]
    if inputs.notes:
        lines += ["", "Notes:", *[f"- {n}" for n in inputs.notes]]
    atomic_write(path, "\n".join(lines) + "\n")


def plot(result: dict, header: dict) -> bytes:
    """The figure: per score and task group, each metric's point estimate and CI per policy
    (rliable's interval-estimate plot) and the performance profile with its CI band
    (``rliable.plot_utils.plot_performance_profiles``). PNG bytes with the provenance footer."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import plot_utils

    from findpath_env.render import figure_png

    panels = [(score, group, entries) for score in SCORES
              for group, entries in result[score]["groups"].items()
              if any("IQM" in e for e in entries.values())]
    policies = list(dict.fromkeys(p for _, _, entries in panels for p in entries))
    palette = plt.get_cmap("tab10" if len(policies) <= 10 else "tab20").colors
    colours = {p: palette[i % len(palette)] for i, p in enumerate(policies)}
    fig, axes = plt.subplots(max(len(panels), 1), len(METRICS) + 1, squeeze=False,
                             figsize=(3.0 * (len(METRICS) + 1), 0.6 + 0.32 * len(policies) * max(len(panels), 1)
                                      + 1.2 * max(len(panels), 1)))
    for row, (score, group, entries) in enumerate(panels):
        shown = [p for p in policies if "IQM" in entries.get(p, {})]
        for col, metric in enumerate(METRICS):
            ax = axes[row, col]
            for y, policy in enumerate(shown):
                e = entries[policy]
                lo, hi = e[f"{metric}_ci"]
                ax.barh(y, hi - lo, left=lo, height=0.6, color=colours[policy], alpha=0.75)
                ax.vlines(e[metric], y - 0.3, y + 0.3, color="k", alpha=0.6)
            ax.set_yticks(range(len(shown)))
            ax.set_yticklabels(shown if col == 0 else [], fontsize=7)
            ax.set_title(f"{metric}" + (f"\n{score}, {group}" if col == 0 else ""), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(True, axis="x", alpha=0.25)
        ax = axes[row, -1]
        taus = np.array(result[score]["taus"])
        plot_utils.plot_performance_profiles(
            {p: np.array(entries[p]["profile"]) for p in shown}, taus,
            {p: np.array(entries[p]["profile_ci"]) for p in shown}, ax=ax,
            colors={p: colours[p] for p in shown}, xlabel=f"{score} score (tau)",
            ylabel="fraction of runs > tau", labelsize=7, ticklabelsize=7)
        ax.set_title("performance profile", fontsize=8)
        if row == 0:
            ax.legend(fontsize=6, loc="lower left")
    if not panels:
        axes[0, 0].text(0.5, 0.5, "no policy with 2 or more seeds", ha="center")
    return figure_png(fig, header, dpi=110)


def write_aggregate(inputs: Inputs, out_dir: Path, command: str, reps: int = DEFAULT_REPS,
                    seed: int = DEFAULT_SEED) -> dict[str, Any]:
    """``aggregate.json``, ``aggregate.md`` and ``aggregate.png`` in ``out_dir`` (atomically)."""
    from findpath_env.records import atomic_write, atomic_write_bytes, provenance

    header = provenance(command)
    result = aggregate(inputs, reps, seed)
    atomic_write_bytes(out_dir / "aggregate.png", plot(result, header))
    write_markdown(result, inputs, header, out_dir / "aggregate.md", "aggregate.png", reps, seed)
    doc = {"provenance": header, "inputs": inputs.sources, "bootstrap": {
               "reps": reps, "seed": seed, "confidence_level": 0.95, "method": "percentile",
               "stratified": "runs resampled within each task"},
           "metrics": list(METRICS), "normaliser": NORMALISER, "aggregates": result,
           "per_seed": [{"policy": r.policy, "env": r.env, "tier": r.tier, "seeds": list(r.seeds),
                         "success_rate_per_seed": list(r.scores), "source": r.source}
                        for r in inputs.runs],
           "reference_success": inputs.reference, "learning_curves": inputs.curves,
           "notes": inputs.notes}
    atomic_write(out_dir / "aggregate.json", json.dumps(doc, indent=1))
    return doc


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.aggregate", description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", help="benchmark.json files of findpath benchmark")
    parser.add_argument("--out", default="results/aggregate", help="directory of aggregate.*")
    parser.add_argument("--reps", type=int, default=DEFAULT_REPS,
                        help=f"bootstrap resamples (>= 100, default {DEFAULT_REPS})")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the bootstrap")
    args = parser.parse_args(argv)
    try:
        missing = missing_dependency()
        if missing:
            raise UserError(f"{missing} is missing: pip install 'findpath[sweep]'")
        at_least(args.reps, 100, "--reps")
        out = output_dir(args.out)
        inputs = read_files(args.files)
        command = "python -m agents.aggregate " + " ".join(sys.argv[1:] if argv is None else argv)
        write_aggregate(inputs, out, command, args.reps, args.seed)
    except UserError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    print(f"aggregate: {len(inputs.runs)} policy rows from {len(args.files)} file(s) -> "
          f"{out / 'aggregate.json'}, {out / 'aggregate.md'}, {out / 'aggregate.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
