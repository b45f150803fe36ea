"""``findpath leaderboard``: the results page of the documentation and the README's table, written
from the committed benchmark reports.

    findpath leaderboard [--results results] [--aggregate results/aggregate/aggregate.json]
                         [--out docs/leaderboard.md] [--readme README.md] [--check]

* **What it reads.** Every ``benchmark.json`` under ``--results`` (what ``findpath benchmark``
  writes) and the cross-task aggregate of ``python -m agents.aggregate`` (``--aggregate``). The
  leaderboard's reports are the aggregate's inputs: a row is on the leaderboard only if its
  held-out scores went into the rliable aggregate, and its per-seed scores there must be the
  report's (a stale aggregate is an error). Every other ``benchmark.json`` is listed below the
  leaderboard as a report outside it, with its seeds and the title of the ``README.md`` beside
  it (what it is: a probe, a superseded variant).
* **What it writes.** ``--out``: per task (env, tier), every policy's held-out success with its
  95 % CI, the gain over the closed-loop expert, violations, traps, timeouts, time to target,
  seeds, budget, the row's model and the command that evaluates it again, the reports'
  learning-curve figures and commands; above them the aggregate's IQM and performance
  profiles. ``--readme``: the table between ``<!-- leaderboard:start -->`` and
  ``<!-- leaderboard:end -->`` (per task: the expert, the best policy from scratch, the best
  residual and DAgger), from the same numbers. ``--check`` writes nothing and fails if either
  file differs from what it would write.
* **Errors.** A file that cannot be read, is not JSON, or lacks a field the page needs is one
  line naming the file, the row and the field (``findpath leaderboard: error: ...``).

Paths in the reports (``model``) are relative to the repository root, the parent of
``--results``; the page links them the same way, so ``--out`` belongs at the documentation's root
(the site build copies ``results/`` beside it).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.aggregate import env_label, policy_label
from agents.user_input import UserError

#: reference rows: evaluated once, no training seeds (as in agents.aggregate)
REFERENCES = ("expert", "expert-zoh")
EXPERT = "expert"
#: the package's rule for a learning claim: at least this many training seeds per row
MIN_SEEDS = 5
FROM_SCRATCH = ("ppo", "sac", "td3")
IMITATION = ("bc", "dagger", "bc-ppo")
DEFAULT_TIER = "random"
MARK_START = "<!-- leaderboard:start -->"
MARK_END = "<!-- leaderboard:end -->"
#: the fields every row needs, with what each must be
RATE_FIELDS = ("success_rate", "violation_rate", "trap_rate", "timeout_rate")


@dataclass(frozen=True)
class Row:
    """One policy on one task, from one report."""
    policy: str            # the label: ``residual-ppo@ppo_steered`` for a --conf-file variant
    env: str               # the label: ``FindPathNPoint-v0[dim=3]`` for a report's --env-kwargs
    tier: str
    seeds: tuple[int, ...]
    episodes: int
    success: float
    success_ci: tuple[float, float]
    violation: float
    violation_types: dict[str, float]
    trap: float
    timeout: float
    time_to_target: float | None
    per_seed: tuple[float, ...]
    timesteps: int | None
    model: str | None
    model_seed: int | None
    source: str
    env_id: str = ""       # the env id itself
    env_options: dict = field(default_factory=dict)   # the report's --env-kwargs
    trained_on: str | None = None                     # a row scored on another tier than its own

    @property
    def task(self) -> str:
        return f"{self.env}/{self.tier}"

    @property
    def trained(self) -> bool:
        return self.policy not in REFERENCES


@dataclass
class Report:
    """One ``benchmark.json``: its rows, provenance and budget."""
    path: str
    rows: list[Row]
    provenance: dict[str, Any]
    heldout_seed: int
    eval_episodes: int
    conf_file: str | None


@dataclass
class Board:
    """Everything the page shows."""
    reports: list[Report]                   # the leaderboard's, in the aggregate's order
    others: list[Report]                    # every other benchmark.json
    aggregate: dict[str, Any]
    aggregate_path: str
    root: Path
    tasks: dict[str, list[Row]] = field(default_factory=dict)


# ---------------------------------------------------------------------- reading
def _need(obj: dict, key: str, where: str) -> Any:
    if key not in obj:
        raise UserError(f"{where}: no {key!r}")
    return obj[key]


def _number(value: Any, where: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        rng = f" in [{lo:g}, {hi:g}]" if math.isfinite(lo) and math.isfinite(hi) else ""
        raise UserError(f"{where} must be a number{rng}, got {value!r}")
    return float(value)


def _interval(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise UserError(f"{where} must be a [low, high] pair, got {value!r}")
    lo, hi = (_number(v, where, 0.0, 1.0) for v in value)
    return lo, hi


def read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise UserError(f"{path}: cannot read it ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise UserError(f"{path}: not JSON ({exc.msg}, line {exc.lineno})") from None


def parse_row(row: Any, where: str, budget: dict, source: str) -> Row:
    """One ``rows[i]`` entry of a report with ``budget``; a :class:`UserError` naming ``where``
    and the field. Policies and envs are labelled as the aggregate labels them
    (:func:`agents.aggregate.policy_label`, :func:`agents.aggregate.env_label`)."""
    if not isinstance(row, dict):
        raise UserError(f"{where} is not an object")
    policy, env_id, tier = (str(_need(row, k, where)) for k in ("policy", "env", "tier"))
    env = env_label(env_id, budget)
    where += f" ({policy} {env} {tier})"
    rates = {k: _number(_need(row, k, where), f"{where}: {k!r}", 0.0, 1.0) for k in RATE_FIELDS}
    ci = _interval(_need(row, "success_rate_ci", where), f"{where}: 'success_rate_ci'")
    seeds = _need(row, "seeds", where)
    if not isinstance(seeds, list) or not all(isinstance(s, int) for s in seeds):
        raise UserError(f"{where}: 'seeds' must be a list of integers, got {seeds!r}")
    episodes = int(_number(_need(row, "episodes", where), f"{where}: 'episodes'", 1, math.inf))
    ttt = row.get("time_to_target")
    ttt = None if ttt is None else _number(ttt, f"{where}: 'time_to_target'", 0.0)
    types = row.get("violation_rate_by_type") or {}
    if not isinstance(types, dict):
        raise UserError(f"{where}: 'violation_rate_by_type' must be an object, got {types!r}")
    types = {str(k): _number(v, f"{where}: 'violation_rate_by_type'", 0.0, 1.0)
             for k, v in types.items()}
    per_seed: tuple[float, ...] = ()
    model = model_seed = timesteps = None
    if policy not in REFERENCES:
        values = _need(row, "success_rate_per_seed", where)
        if not isinstance(values, list) or len(values) != len(seeds):
            raise UserError(f"{where}: 'success_rate_per_seed' must be a list with one value per "
                            f"entry of 'seeds' ({seeds!r})")
        per_seed = tuple(_number(v, f"{where}: 'success_rate_per_seed'", 0.0, 1.0) for v in values)
        model = row.get("model")
        if model is not None and not isinstance(model, str):
            raise UserError(f"{where}: 'model' must be a path or null, got {model!r}")
        model_seed = row.get("model_seed")
        timesteps = row.get("timesteps")
        if timesteps is not None:
            timesteps = int(_number(timesteps, f"{where}: 'timesteps'", 0, math.inf))
        policy = policy_label(policy, budget, row)
    return Row(policy, env, tier, tuple(seeds), episodes, rates["success_rate"], ci,
               rates["violation_rate"], types, rates["trap_rate"], rates["timeout_rate"], ttt,
               per_seed, timesteps, model, model_seed, source, env_id,
               dict(budget.get("env_kwargs") or {}), row.get("trained_on"))


def read_report(path: Path, root: Path) -> Report:
    """One ``benchmark.json``, every field the page shows checked."""
    source = path.relative_to(root).as_posix() if path.is_relative_to(root) else str(path)
    doc = read_json(path)
    if not isinstance(doc, dict) or not isinstance(doc.get("rows"), list):
        raise UserError(f"{source}: no 'rows' list (not a benchmark.json of findpath benchmark)")
    prov = _need(doc, "provenance", source)
    if not isinstance(prov, dict) or not isinstance(prov.get("command"), str):
        raise UserError(f"{source}: 'provenance' must name the 'command' that wrote it")
    budget = _need(doc, "budget", source)
    if not isinstance(budget, dict):
        raise UserError(f"{source}: 'budget' must be an object, got {budget!r}")
    heldout = int(_number(_need(budget, "heldout_seed", f"{source}: budget"),
                          f"{source}: budget 'heldout_seed'", 0, math.inf))
    episodes = int(_number(_need(budget, "eval_episodes", f"{source}: budget"),
                           f"{source}: budget 'eval_episodes'", 1, math.inf))
    conf = budget.get("conf_file")
    rows = [parse_row(r, f"{source}: rows[{i}]", budget, source) for i, r in enumerate(doc["rows"])]
    if not rows:
        raise UserError(f"{source}: 'rows' is empty")
    return Report(source, rows, prov, heldout, episodes, conf)


def _check_aggregate(agg: Any, where: str) -> list[str]:
    """The aggregate's input files; a :class:`UserError` if it is not an aggregate.json."""
    if not isinstance(agg, dict):
        raise UserError(f"{where}: not an aggregate.json of agents.aggregate (not an object)")
    for key in ("inputs", "per_seed", "aggregates", "provenance"):
        _need(agg, key, where)
    inputs = agg["inputs"]
    if not isinstance(inputs, list) or not all(isinstance(i, dict) and "file" in i for i in inputs):
        raise UserError(f"{where}: 'inputs' must be a list of {{'file': ...}} objects")
    return [str(i["file"]) for i in inputs]


def read_board(results: Path, aggregate: Path) -> Board:
    """Every report under ``results`` and the aggregate, cross-checked."""
    results = results.resolve()
    root = results.parent
    if not results.is_dir():
        raise UserError(f"{results}: --results is not a directory")
    agg_path = aggregate if aggregate.is_absolute() else Path.cwd() / aggregate
    agg_name = (agg_path.resolve().relative_to(root).as_posix()
                if agg_path.resolve().is_relative_to(root) else str(aggregate))
    agg = read_json(agg_path)
    inputs = _check_aggregate(agg, agg_name)
    found = {p.relative_to(root).as_posix(): p for p in sorted(results.rglob("benchmark.json"))}
    missing = [f for f in inputs if f not in found]
    if missing:
        raise UserError(f"{agg_name}: its input {missing[0]} is not under {results.name}/")
    reports = {name: read_report(path, root) for name, path in found.items()}
    board = Board([reports[f] for f in inputs], [r for n, r in reports.items() if n not in inputs],
                  agg, agg_name, root)
    seen: dict[tuple[str, str], Row] = {}
    for rep in board.reports:
        for row in rep.rows:
            key = (row.policy, row.task)
            if key in seen:
                if row.trained:
                    raise UserError(f"{rep.path}: {row.policy} on {row.task} is also in "
                                    f"{seen[key].source}; a row belongs to one report")
                continue  # the same reference row in two reports of one task: the first is kept
            if row.trained and len(row.seeds) < MIN_SEEDS:
                raise UserError(f"{rep.path}: {row.policy} on {row.task} has {len(row.seeds)} "
                                f"seeds; a leaderboard row needs at least {MIN_SEEDS}")
            seen[key] = row
            board.tasks.setdefault(row.task, []).append(row)
    _check_per_seed(board)
    return board


def _check_per_seed(board: Board) -> None:
    """The aggregate's per-seed scores are the reports' (else it is stale)."""
    rows = {(r.policy, r.task): r for rs in board.tasks.values() for r in rs if r.trained}
    agg_rows = set()
    for i, entry in enumerate(board.aggregate["per_seed"]):
        where = f"{board.aggregate_path}: per_seed[{i}]"
        if not isinstance(entry, dict):
            raise UserError(f"{where} is not an object")
        task = f"{_need(entry, 'env', where)}/{_need(entry, 'tier', where)}"
        policy = str(_need(entry, "policy", where))
        row = rows.get((policy, task))
        if row is None:
            raise UserError(f"{where}: {policy} on {task} is in no report of the leaderboard; "
                            "run python -m agents.aggregate again")
        if tuple(_need(entry, "success_rate_per_seed", where)) != row.per_seed:
            raise UserError(f"{where}: {policy} on {task} differs from {row.source}'s per-seed "
                            "success; the aggregate is stale: run python -m agents.aggregate again")
        agg_rows.add((policy, task))
    extra = sorted(set(rows) - agg_rows)
    if extra:
        raise UserError(f"{board.aggregate_path}: has no per-seed scores for {extra[0][0]} on "
                        f"{extra[0][1]} ({rows[extra[0]].source}); run python -m agents.aggregate again")


# ---------------------------------------------------------------------- formatting
def pct(x: float) -> str:
    """A rate in percent, one decimal, no trailing ``.0``: ``0.9984`` -> ``99.8``."""
    s = f"{100 * x:.1f}"
    return s[:-2] if s.endswith(".0") else s


def success_cell(row: Row) -> str:
    lo, hi = row.success_ci
    return f"{pct(row.success)} % [{pct(lo)}, {pct(hi)}]"


def gain_cell(row: Row, expert: Row | None) -> str:
    """Points above (+) or below the closed-loop expert, and whether the 95 % CIs are apart."""
    if expert is None or not row.trained:
        return ""
    gain = 100 * (row.success - expert.success)
    apart = row.success_ci[0] > expert.success_ci[1] or row.success_ci[1] < expert.success_ci[0]
    return f"{gain:+.1f}" + (" (CIs apart)" if apart else "")


def violation_cell(row: Row) -> str:
    cell = f"{pct(row.violation)} %"
    types = sorted(((v, k) for k, v in row.violation_types.items() if v > 0), reverse=True)
    if row.violation > 0 and types:
        cell += " (" + ", ".join(f"{k} {pct(v)}" for v, k in types[:3]) + ")"
    return cell


def budget_cell(row: Row) -> str:
    if not row.trained:
        return ""
    if row.timesteps is None:
        return "its hyperparameter file"
    t = row.timesteps
    return f"{t / 1e6:g}M" if t >= 1_000_000 else f"{t // 1000}k"


def seeds_cell(row: Row) -> str:
    if not row.trained:
        return ""
    return f"{len(row.seeds)}: " + ", ".join(pct(v) for v in row.per_seed)


def link(path: str, text: str | None = None) -> str:
    return f"[{text or path}]({path})"


def eval_command(row: Row, report: Report) -> str:
    """The ``findpath eval`` call that scores the row's model (or the expert) on the report's
    held-out episodes again."""
    policy = row.model if row.trained else row.policy
    cmd = f"findpath eval --policy {policy}"
    if not row.trained:
        cmd += f" --env {row.env_id}"
    if row.tier != DEFAULT_TIER or row.trained_on:
        cmd += f" --scenario {row.tier}"
    if row.env_options:
        cmd += " --env-kwargs " + " ".join(f"{k}={v}" for k, v in sorted(row.env_options.items()))
    return cmd + f" --episodes {report.eval_episodes} --seed {report.heldout_seed}"


def curve_figure(report: Report, env: str, tier: str, root: Path) -> str | None:
    """The learning-curve figure ``findpath benchmark`` writes beside the report for a task."""
    suffix = env if tier == DEFAULT_TIER else f"{env}_{tier}"
    path = Path(report.path).parent / f"learning_curves_{suffix}.png"
    return path.as_posix() if (root / path).is_file() else None


def _report_of(board: Board, row: Row) -> Report:
    return next(r for r in board.reports if r.path == row.source)


def _readme_title(report: Report, root: Path) -> tuple[str, str]:
    """The link to a report outside the leaderboard and what it is (its README's title)."""
    folder = Path(report.path).parent
    readme = root / folder / "README.md"
    if readme.is_file():
        first = next((ln for ln in readme.read_text().splitlines() if ln.startswith("# ")), "")
        return (folder / "README.md").as_posix(), first[2:].strip()
    return (folder / "benchmark.md").as_posix(), ""


# ---------------------------------------------------------------------- the page
HEADER = """# Leaderboard

<!-- Written by `findpath leaderboard` from results/**/benchmark.json and the aggregate. Do not
edit: run `findpath leaderboard` again. -->

Every trained row is one policy trained with {min_seeds} or more seeds, each seed's model (the
checkpoint with the best success in its own periodic evaluations) scored on the same held-out
episodes as the expert (reset seeds from {heldout:,}, disjoint from every training and
evaluation seed), the seeds' episodes pooled with 95 % bootstrap CIs over episodes: the
[benchmark protocol](benchmark.md). *vs expert* is the difference in points from the closed-loop
expert's success on the same episodes; *CIs apart* when the two 95 % intervals do not overlap.
*Time to target* is the mean over successful episodes, in the env's time unit (seconds for the
arms). A row's model is one seed's, the one its report names (the seed with the best periodic
success; BC and DAgger, which have no periodic evaluation: seed 0); the command under each table
scores it on the same held-out episodes (its `model_metrics` in the report).
"""


def aggregate_section(board: Board) -> list[str]:
    agg = board.aggregate
    groups = agg["aggregates"].get("success", {}).get("groups", {})
    norm = agg["aggregates"].get("expert-normalised", {}).get("groups", {})
    names = list(groups)
    lines = ["## Over all tasks: rliable aggregate", "",
             "IQM of the per-seed held-out success (rliable, Agarwal et al. 2021) with 95 % "
             "stratified-bootstrap CIs, over every task a policy was run on and per tier; "
             "*normalised* divides each score by the closed-loop expert's success on its task "
             "(1 = the expert's level). Performance profiles and interval estimates: the figure. "
             f"Written by `{agg['provenance'].get('command', '?')}` (commit "
             f"`{agg['provenance'].get('commit', '?')}`, {agg['provenance'].get('date', '?')}; "
             f"{link(str(Path(board.aggregate_path).with_suffix('.md').as_posix()), 'the full tables')}).",
             "",
             "| policy | " + " | ".join(f"IQM, {g}" for g in names) + " | IQM normalised, all tasks |",
             "|---|" + "---|" * (len(names) + 1)]
    policies = list(groups.get(names[0], {})) if names else []

    def cell(entry: dict | None) -> str:
        if not entry or "IQM" not in entry:
            return "–"
        lo, hi = entry["IQM_ci"]
        return f"{entry['IQM']:.3f} [{lo:.3f}, {hi:.3f}]"

    first = names[0] if names else None
    for p in policies:
        lines.append(f"| {p} | " + " | ".join(cell(groups[g].get(p)) for g in names)
                     + f" | {cell(norm.get(first, {}).get(p))} |")
    png = Path(board.aggregate_path).with_suffix(".png").as_posix()
    if (board.root / png).is_file():
        lines += ["", f"![Performance profiles and IQM with 95 % CIs]({png})"]
    return lines + [""]


def task_section(board: Board, task: str, rows: list[Row]) -> list[str]:
    env, tier = task.split("/", 1)
    expert = next((r for r in rows if r.policy == EXPERT), None)
    lines = [f"## {env}, {tier}", "",
             "| policy | success [95 % CI] | vs expert | violations | traps | timeouts | "
             "time to target | seeds: success per seed | budget (steps) | model |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    ordered = sorted(rows, key=lambda r: (r.trained, -r.success))
    for r in ordered:
        ttt = "" if r.time_to_target is None else f"{r.time_to_target:.1f}"
        model = link(r.model, f"seed {r.model_seed}") if r.model else ""
        lines.append(f"| {r.policy} | {success_cell(r)} | {gain_cell(r, expert)} | "
                     f"{violation_cell(r)} | {pct(r.trap)} % | {pct(r.timeout)} % | {ttt} | "
                     f"{seeds_cell(r)} | {budget_cell(r)} | {model} |")
    lines += ["", "Evaluate a row again:", ""]
    for r in ordered:
        if r.trained and not r.model:
            continue
        lines.append(f"- {r.policy}: `{eval_command(r, _report_of(board, r))}`")
    sources = [rep for rep in board.reports if rep.path in {r.source for r in rows}]
    lines += ["", "Trained and reported by:", ""]
    for rep in sources:
        md = Path(rep.path).with_suffix(".md").as_posix()
        prov = rep.provenance
        lines.append(f"- `{prov['command']}` (commit `{prov.get('commit', '?')}`, "
                     f"{prov.get('date', '?')}; {link(md)})")
    lines.append("")
    for rep in sources:  # the figure of the tier each row was trained on
        figures = {curve_figure(rep, r.env_id, r.trained_on or r.tier, board.root)
                   for r in rows if r.source == rep.path and r.trained}
        for fig in sorted(f for f in figures if f):
            lines += [f"![Learning curves, {env} {tier} ({rep.path})]({fig})", ""]
    return lines


def others_section(board: Board) -> list[str]:
    if not board.others:
        return []
    lines = ["## Reports outside the leaderboard", "",
             "These `benchmark.json` files are not inputs of the aggregate, so none of their rows "
             "is on the leaderboard: probes with fewer seeds than a learning claim needs, or "
             "variants that later settings superseded.", "",
             "| report | what it is | policies (seeds) |", "|---|---|---|"]
    for rep in board.others:
        target, title = _readme_title(rep, board.root)
        trained = [r for r in rep.rows if r.trained]
        pols = ", ".join(f"{r.policy} on {r.task} ({len(r.seeds)})" for r in trained)
        lines.append(f"| {link(target, Path(rep.path).parent.as_posix())} | {title} | {pols} |")
    return lines + [""]


def page(board: Board) -> str:
    heldout = board.reports[0].heldout_seed if board.reports else 0
    lines = [HEADER.format(min_seeds=MIN_SEEDS, heldout=heldout), *aggregate_section(board)]
    for task, rows in board.tasks.items():
        lines += task_section(board, task, rows)
    lines += others_section(board)
    return "\n".join(lines).rstrip() + "\n"


def _best(rows: list[Row], pick, row_pick=lambda r: True) -> Row | None:
    chosen = [r for r in rows if r.trained and pick(r.policy) and row_pick(r)]
    return max(chosen, key=lambda r: (r.success, -r.violation)) if chosen else None


def generalists(board: Board) -> dict[str, Row]:
    """Per env, the residual scored on several of its tiers whose worst tier is best, as its row
    per task. The same models are one report's trained policy on one training tier (a row scored
    off that tier names it in ``trained_on``), whether that tier is a mixture of the others or
    one of them (a residual trained on the hard tier and deployed gated)."""
    families: dict[tuple[str, str, str, str], dict[str, Row]] = {}
    for rows in board.tasks.values():
        for r in rows:
            if r.trained and r.policy.startswith("residual-"):
                base = r.policy.split("[", 1)[0]
                key = (r.env, r.source, base, r.trained_on or r.tier)
                families.setdefault(key, {})[r.task] = r
    best: dict[str, dict[str, Row]] = {}
    for (env, *_), by_task in families.items():
        if len(by_task) < 2:
            continue
        worst = min(r.success for r in by_task.values())
        if env not in best or worst > min(r.success for r in best[env].values()):
            best[env] = by_task
    return {task: r for by_task in best.values() for task, r in by_task.items()}


def readme_table(board: Board) -> str:
    """The README's headline table: per task the expert, the best from scratch, the best residual,
    the best residual trained on all of the env's tiers at once (one model scored on each) and
    DAgger (held-out success with 95 % CIs)."""
    lines = ["| task | expert | best from scratch | best residual on the expert | "
             "one residual for every tier | DAgger |",
             "|---|---|---|---|---|---|"]
    generalist = generalists(board)
    for task, rows in board.tasks.items():
        env, tier = task.split("/", 1)
        expert = next((r for r in rows if r.policy == EXPERT), None)
        # a --conf-file variant (``ppo@ppo_fast``) is from scratch as much as the packaged file's
        picks = [_best(rows, lambda p: p.split("@")[0] in FROM_SCRATCH),
                 _best(rows, lambda p: p.startswith("residual-")),
                 generalist.get(task),
                 _best(rows, lambda p: p == "dagger")]
        cells = [success_cell(expert) if expert else "–"]
        for r in picks:
            cells.append("–" if r is None else f"{success_cell(r)} {r.policy}")
        lines.append(f"| {env} `{tier}` | " + " | ".join(cells) + " |")
    counts = sorted({len(r.seeds) for rs in board.tasks.values() for r in rs if r.trained})
    seeds = "-".join(str(c) for c in (counts[0], counts[-1]) if c) if len(counts) > 1 else str(counts[0])
    lines += ["", f"Held-out success with 95 % CIs, {seeds} training seeds per row. Every row, "
              "with violations, traps, budgets and the models: "
              "[the leaderboard](docs/leaderboard.md)."]
    return "\n".join(lines)


def with_readme_table(readme: str, table: str, where: str) -> str:
    """``readme`` with the text between the markers replaced by ``table``."""
    start, end = readme.find(MARK_START), readme.find(MARK_END)
    if start < 0 or end < start:
        raise UserError(f"{where}: no {MARK_START} ... {MARK_END} block for the table")
    return readme[:start + len(MARK_START)] + "\n" + table + "\n" + readme[end:]


# ---------------------------------------------------------------------- the command
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", default="results",
                   help="the directory searched for benchmark.json files (default: results)")
    p.add_argument("--aggregate", default=None,
                   help="the cross-task aggregate.json of python -m agents.aggregate "
                        "(default: RESULTS/aggregate/aggregate.json)")
    p.add_argument("--out", default="docs/leaderboard.md",
                   help="the page to write (default: docs/leaderboard.md)")
    p.add_argument("--readme", default="README.md",
                   help="the README whose table between the leaderboard markers is rewritten "
                        "(default: README.md; 'none' to leave it)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; fail if --out or --readme differ from what would be written")


def run(args: argparse.Namespace) -> int:
    from findpath_env.records import atomic_write

    results = Path(args.results)
    aggregate = Path(args.aggregate) if args.aggregate else results / "aggregate" / "aggregate.json"
    board = read_board(results, aggregate)
    outputs = {Path(args.out): page(board)}
    if args.readme != "none":
        readme = Path(args.readme)
        try:
            text = readme.read_text()
        except OSError as exc:
            raise UserError(f"{readme}: cannot read it ({exc.strerror})") from None
        outputs[readme] = with_readme_table(text, readme_table(board), str(readme))
    if args.check:
        stale = [str(p) for p, text in outputs.items() if not p.is_file() or p.read_text() != text]
        if stale:
            raise UserError(f"{', '.join(stale)} differ from the results: run findpath leaderboard")
        print("leaderboard up to date")
        return 0
    for path, text in outputs.items():
        atomic_write(path, text)
        print(f"wrote {path}")
    return 0
