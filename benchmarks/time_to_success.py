"""Time to a good policy: wall time and decisions until the EvalCallback first reports 90 % and
95 % success, per algorithm and task, several seeds, side by side in one invocation.

    OMP_NUM_THREADS=1 python benchmarks/time_to_success.py --algos ppo \\
        --envs FindPath2Point-v0,FindPath2Arm-v0 --conf-file ppo=configs/hyperparams/ppo_fast.yml \\
        --seeds 5 --eval-freq 10000 --callback-episodes 50 --out results/time_to_success

Each run is the benchmark's trial (:func:`agents.sweeps.benchmark.trial.run_trial`: ``findpath train``'s
:func:`agents.training.loop.train` on the hyperparameter file, then the held-out evaluation of its
``best_model.zip`` on ``--eval-episodes`` episodes from the benchmark's held-out seed), so the
thing timed is what ``findpath train`` and ``findpath benchmark`` run. The runs go to
``<runs-dir>/<label>/<policy>/<env>/<tier>/seed<k>/`` (``<label>``: the hyperparameter file's
stem, ``packaged`` for ``configs/hyperparams/<algo>.yml``), the benchmark's layout, so
``findpath benchmark --report-only --runs-dir <runs-dir>/<label> [--conf-file FILE]`` writes their
benchmark rows without training again.

Runs are interleaved seed by seed (seed 0 of every algorithm and task, then seed 1, ...), so the
rows share the machine's load as equally as one process can. Wall time is measured from just
before the trial starts (env and model construction included) to the end of the evaluation that
first reaches the threshold; it is reported as run (EvalCallback evaluations included, as a user
sees it) and without the time spent inside the EvalCallback's evaluations. The load average at
the start and end of each run is recorded: the machine may be shared.

Resumable: a finished run keeps its record (``time_to_success.json`` in its directory) and is
not run again. An interrupted one continues from its last checkpoint (``findpath train
--resume``: model, replay buffer, normalisation statistics), with its curve and clocks as they
stood at that checkpoint (``time_to_success.partial.json``, written after each checkpoint), so
its wall and CPU times are the sums over its segments: what it would have taken in one go, plus
each restart's loading (the work after the last checkpoint is lost and done again, counted
once). The record counts its ``segments`` (the per-seed table shows them). A run interrupted
before its first checkpoint, or whose last checkpoint is newer than its clocks (killed between
the two writes), is started afresh. A file named ``PAUSE`` in ``--runs-dir`` stops the
invocation before its next run (the report is written first): the machine can be handed to
something else without losing a run. ``--hyperparams ALGO.key=value`` overrides a file's block for probing: the resolved file
is written to ``<runs-dir>/<label>.yml`` (``<label>``: the file's stem plus a hash of the
overrides) and the runs use it, so every run names the exact settings it had.

Writes ``<out>.json``, ``<out>.md`` and ``<out>.png`` (success against wall time, one line per
seed), each with the command, commit and machine (:func:`findpath_env.records.provenance`).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

THRESHOLDS = (0.90, 0.95)
RECORD_NAME = "time_to_success.json"
#: an unfinished run's curve and clocks at its last checkpoint (what a resumed run continues)
PARTIAL_NAME = "time_to_success.partial.json"
#: a file of this name in --runs-dir stops the invocation before its next run
PAUSE_NAME = "PAUSE"


# ---------------------------------------------------------------------- arguments
def per_algo(value: str, algos: list[str], flag: str, cast=int) -> dict[str, Any]:
    """``"20000"`` (every key) or ``"ppo=20000,sac=5000"`` as ``{key: value}`` over ``algos``
    (policies or env ids; None for keys it does not name), the unnamed value under ``None``."""
    from agents.user_input import UserError

    default, named = None, {}
    for item in (value.split(",") if value else []):
        key, sep, v = item.partition("=")
        try:
            parsed = cast(v.strip() if sep else item.strip())
        except ValueError:
            raise UserError(f"{flag}: {item!r} is not ALGO=VALUE or VALUE") from None
        if not sep:
            default = parsed
        elif key.strip() not in algos:
            raise UserError(f"{flag}: {key.strip()!r} is not one of {algos}")
        else:
            named[key.strip()] = parsed
    out = {a: named.get(a) for a in algos}
    out[None] = default
    return out


def _pick(values: dict[str, Any], policy: str, env: str):
    """A per-key setting of one run: its policy's, else its env's, else the unnamed one."""
    for key in (policy, env, None):
        if values.get(key) is not None:
            return values[key]
    return None


def resolved_conf_file(algo: str, conf_file: str | None, overrides: dict[str, Any],
                       runs: Path) -> tuple[str | None, str]:
    """``(conf_file, label)`` of one algorithm's runs: the file as given (None: the packaged
    one) and its label, or, with ``overrides``, a file written into ``runs`` whose every env
    block has them applied."""
    import yaml

    from agents.training.hyperparams import hyperparams_path
    from findpath_env.records import atomic_write
    from findpath_env.scenario import load_yaml

    source = Path(conf_file) if conf_file else hyperparams_path(algo)
    label = source.stem if conf_file else "packaged"
    if not overrides:
        return (str(source.resolve()) if conf_file else None), label
    table = load_yaml(source, "hyperparameter file") or {}
    digest = hashlib.sha1(json.dumps(overrides, sort_keys=True, default=str).encode()).hexdigest()[:8]
    label = f"{source.stem}+{digest}"
    for env, block in table.items():
        if env != "residual" and isinstance(block, dict):
            block.update(overrides)
    header = (f"# {source.name} with --hyperparams "
              f"{' '.join(f'{k}={v}' for k, v in overrides.items())}\n")
    path = runs / f"{label}.yml"
    atomic_write(path, header + yaml.safe_dump(table, sort_keys=False))
    return str(path.resolve()), label


# ---------------------------------------------------------------------- one run
def _instrument_evaluations(seconds: list[float]) -> None:
    """Accumulate the wall time SB3's EvalCallback spends in ``evaluate_policy`` into
    ``seconds[0]`` (it calls the function by its name in ``stable_baselines3.common.callbacks``)."""
    from stable_baselines3.common import callbacks

    original = getattr(callbacks.evaluate_policy, "__wrapped__", callbacks.evaluate_policy)

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            seconds[0] += time.perf_counter() - start

    timed.__wrapped__ = original
    callbacks.evaluate_policy = timed


def crossing(curve: list[dict[str, float]], threshold: float) -> dict[str, float] | None:
    """The first evaluation of ``curve`` at or above ``threshold`` success, or None."""
    return next((p for p in curve if p["success_rate"] >= threshold - 1e-12), None)


def resumable(run_dir: Path) -> dict[str, Any] | None:
    """The clocks and curve an interrupted run in ``run_dir`` continues from, or None when it
    must start afresh (no checkpoint yet, or a checkpoint newer than the clocks)."""
    partial, pointer = run_dir / PARTIAL_NAME, run_dir / "checkpoint.json"
    if not (partial.exists() and pointer.exists()):
        return None
    state = json.loads(partial.read_text())
    if json.loads(pointer.read_text())["timesteps"] != state["checkpoint"]["timesteps"]:
        return None
    return state


def run_one(run, run_dir: Path, spec: dict[str, Any], bar_position: int,
            progress: bool, resumed: dict[str, Any] | None = None) -> dict[str, Any]:
    """Train and evaluate one run, from scratch or continuing the interrupted run ``resumed``
    (:func:`resumable`); its record (also written to ``run_dir``)."""
    from tqdm.auto import tqdm

    from agents.sweeps.benchmark.trial import run_trial
    from findpath_env.records import atomic_write

    resumed = resumed or {}
    # the clocks as they stood at the checkpoint this segment continues from
    at = resumed.get("checkpoint", {})
    wall0, cpu0 = at.get("wall_s", 0.0), at.get("cpu_s", 0.0)
    eval_seconds = [at.get("evaluation_wall_s", 0.0)]
    _instrument_evaluations(eval_seconds)
    curve: list[dict[str, float]] = [p for p in resumed.get("curve", [])
                                     if p["timesteps"] <= at.get("timesteps", 0)]
    segments = resumed.get("segments", 0) + 1
    bar = tqdm(total=spec["budget"], desc=f"{run.policy} {run.env} seed {run.seed}",
               unit="step", unit_scale=True, leave=False, position=bar_position,
               disable=not progress, dynamic_ncols=True, initial=at.get("timesteps", 0))
    load_start = resumed.get("load_average_start") or os.getloadavg()
    start = time.perf_counter()
    cpu_start = time.process_time()

    def clocks() -> dict[str, float]:
        wall = wall0 + time.perf_counter() - start
        return {"wall_s": wall, "cpu_s": cpu0 + time.process_time() - cpu_start,
                "evaluation_wall_s": eval_seconds[0]}

    def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
        now = clocks()
        curve.append({"timesteps": int(timesteps), "wall_s": now["wall_s"],
                      "wall_s_without_evaluations": now["wall_s"] - now["evaluation_wall_s"],
                      "cpu_s": now["cpu_s"], "success_rate": success_rate,
                      "mean_reward": mean_reward})
        bar.update(int(timesteps) - bar.n)
        bar.set_postfix_str(f"success {success_rate:.2f}")

    def on_checkpoint(timesteps: int) -> None:  # after the checkpoint is complete
        atomic_write(run_dir / PARTIAL_NAME, json.dumps(
            {"segments": segments, "load_average_start": load_start, "curve": curve,
             "checkpoint": {"timesteps": int(timesteps), **clocks()}}, indent=1))

    summary = run_trial({k: spec[k] for k in ("policy", "env", "tier", "seed", "timesteps",
                                               "eval_freq", "callback_episodes", "save_freq",
                                               "conf_file", "eval_episodes")},
                        run_dir, on_checkpoint=on_checkpoint, on_evaluation=on_evaluation)
    end = clocks()
    bar.close()
    from agents.sweeps.benchmark.trial import drop_resume_state as _drop_resume_state

    _drop_resume_state(run_dir)
    train_wall = json.loads((run_dir / "wall_time.json").read_text())["seconds"]
    record = {"policy": run.policy, "env": run.env, "tier": run.tier, "seed": run.seed,
              "label": spec["label"], "conf_file": spec["conf_file_label"],
              "budget": spec["budget"], "curve": curve, "segments": segments,
              "train_wall_s": train_wall, "trial_wall_s": end["wall_s"],
              "trial_cpu_s": end["cpu_s"], "evaluation_wall_s": end["evaluation_wall_s"],
              "load_average_start": load_start, "load_average_end": os.getloadavg(),
              "heldout_success_rate": summary["success_rate"],
              "heldout_success_rate_ci": summary["success_rate_ci"],
              "heldout_episodes": summary["episodes"]}
    for t in THRESHOLDS:
        hit = crossing(curve, t)
        record[f"to_{round(t * 100)}"] = hit
    atomic_write(run_dir / RECORD_NAME, json.dumps(record, indent=1))
    (run_dir / PARTIAL_NAME).unlink(missing_ok=True)
    return record


# ---------------------------------------------------------------------- report
def _median(values: list[float | None]) -> float | None:
    """Median over seeds, counting a seed that never got there as infinitely slow (None when
    half or more never did, or when nothing was recorded)."""
    if not values or all(v is None for v in values):
        return None
    finite = sorted(math.inf if v is None else v for v in values)
    m = float(np.median(finite))
    return None if math.isinf(m) else m


def summarize_row(records: list[dict[str, Any]], n_seeds: int) -> dict[str, Any]:
    """One row: per-seed crossings and their medians over the seeds run."""
    from agents.training.hyperparams import resolve_config
    from agents.training.sb3_kwargs import updates_per_transition

    first = records[0]
    block = resolve_config(first["policy"].removeprefix("residual-"), first["env"],
                           first["policy"].startswith("residual-"),
                           first["conf_file_path"], {})
    row: dict[str, Any] = {
        "policy": first["policy"], "env": first["env"], "tier": first["tier"],
        "label": first["label"], "conf_file": first["conf_file"], "budget": first["budget"],
        "n_envs": block.get("n_envs"),
        "updates_per_transition": updates_per_transition(
            first["policy"].removeprefix("residual-"), block, int(block.get("n_envs", 1))),
        "seeds": [r["seed"] for r in records], "seeds_planned": n_seeds,
        "heldout_success_rate_per_seed": [r["heldout_success_rate"] for r in records],
        "train_wall_s_per_seed": [r["train_wall_s"] for r in records],
        "transitions_per_s_per_seed": [r["budget"] / r["train_wall_s"] for r in records],
        "final_eval_success_per_seed": [r["curve"][-1]["success_rate"] if r["curve"] else None
                                        for r in records],
    }
    for t in THRESHOLDS:
        key = f"to_{round(t * 100)}"
        hits = [r[key] for r in records]
        for field, name in (("timesteps", "decisions"), ("wall_s", "wall_s"),
                            ("wall_s_without_evaluations", "wall_s_without_evaluations"),
                            ("cpu_s", "cpu_s")):
            per_seed = [None if h is None else h.get(field) for h in hits]
            row[f"{name}_{key}_per_seed"] = per_seed
            row[f"median_{name}_{key}"] = _median(per_seed)
        row[f"seeds_reaching_{round(t * 100)}"] = sum(h is not None for h in hits)
    return row


def _task(r: dict) -> str:
    """The env, with its tier when it is not the default one."""
    from agents.sweeps.benchmark.runs import DEFAULT_TIER, tier_slug

    return r["env"] if r["tier"] == DEFAULT_TIER else f"{r['env']} ({tier_slug(r['tier'])})"


def _cell(v, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def write_report(rows: list[dict], records: list[dict], out: Path, header: dict,
                 settings: dict) -> None:
    from findpath_env.records import atomic_write, atomic_write_bytes

    atomic_write(out.with_suffix(".json"), json.dumps(
        {"provenance": header, "settings": settings, "rows": rows, "runs": records}, indent=1))
    lines = [
        "# Time to a good policy", "", header["markdown"], "",
        f"Each run: `findpath benchmark`'s trial (`findpath train` on the row's hyperparameter file, "
        f"then its `best_model.zip` on {settings['eval_episodes']} held-out episodes from reset "
        f"seed {settings['heldout_seed']}). Thresholds are the first EvalCallback evaluation "
        f"({settings['callback_episodes']} episodes on the run's own evaluation seeds) at or above "
        "90 % / 95 % success; \"wall\" runs from the start of the trial (env and model "
        "construction included) to the end of that evaluation, \"w/o eval\" leaves out the time "
        "inside the EvalCallback's evaluations, \"CPU\" is the process's CPU time to then (what the "
        "wall time would be on an otherwise idle core). Medians over the seeds run, a seed that never got "
        "there counted as slowest (\"–\": half or more never did). Updates per transition: "
        "gradient steps per collected transition (PPO: epochs / minibatch size; off-policy: "
        "gradient steps / (train_freq x n_envs)). Runs interleaved seed by seed in one process "
        "(one torch and one numba thread).", "",
        "| policy | env | hyperparameters | budget | n_envs | updates / transition | seeds | "
        "decisions to 90 % | wall to 90 % (s) | decisions to 95 % | wall to 95 % (s) | "
        "w/o eval to 95 % (s) | CPU to 95 % (s) | seeds at 95 % | held-out success per seed | train wall per seed (s) "
        "| transitions / s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        partial = "" if len(r["seeds"]) >= r["seeds_planned"] else \
            f" (**{len(r['seeds'])} of {r['seeds_planned']}**)"
        upt = r["updates_per_transition"]
        lines.append(
            f"| {r['policy']} | {_task(r)} | `{r['conf_file'] or 'packaged'}` | {r['budget']} | "
            f"{r['n_envs']} | {_cell(upt, '.3g')} | {len(r['seeds'])}{partial} | "
            f"{_cell(r['median_decisions_to_90'], ',.0f')} | {_cell(r['median_wall_s_to_90'], '.0f')} | "
            f"{_cell(r['median_decisions_to_95'], ',.0f')} | {_cell(r['median_wall_s_to_95'], '.0f')} | "
            f"{_cell(r['median_wall_s_without_evaluations_to_95'], '.0f')} | "
            f"{_cell(r['median_cpu_s_to_95'], '.0f')} | "
            f"{r['seeds_reaching_95']}/{len(r['seeds'])} | "
            f"{' / '.join(f'{100 * s:.1f}' for s in r['heldout_success_rate_per_seed'])} | "
            f"{' / '.join(f'{s:.0f}' for s in r['train_wall_s_per_seed'])} | "
            f"{np.median(r['transitions_per_s_per_seed']):,.0f} |")
    lines += ["", "Per seed (decisions and wall seconds to 95 %; load average at start / end):", "",
              "| policy | env | hyperparameters | seed | decisions to 95 % | wall to 95 % (s) | "
              "CPU to 95 % (s) | held-out success | load average | segments |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for rec in records:
        hit = rec["to_95"]
        lines.append(
            f"| {rec['policy']} | {_task(rec)} | `{rec['conf_file'] or 'packaged'}` | {rec['seed']} | "
            f"{_cell(None if hit is None else hit['timesteps'], ',')} | "
            f"{_cell(None if hit is None else hit['wall_s'], '.0f')} | "
            f"{_cell(None if hit is None else hit.get('cpu_s'), '.0f')} | "
            f"{100 * rec['heldout_success_rate']:.1f} % | "
            f"{rec['load_average_start'][0]:.1f} / {rec['load_average_end'][0]:.1f} | "
            f"{rec.get('segments', 1)} |")
    lines += ["", f"![success against wall time]({out.with_suffix('.png').name})", ""]
    atomic_write(out.with_suffix(".md"), "\n".join(lines) + "\n")
    atomic_write_bytes(out.with_suffix(".png"), figure(rows, records, header))


def figure(rows: list[dict], records: list[dict], header: dict) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from findpath_env.render import figure_png

    envs = sorted({r["env"] for r in rows})
    fig, axes = plt.subplots(1, len(envs), figsize=(6.5 * len(envs), 4.2), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, env in zip(axes[0], envs):
        for i, row in enumerate(r for r in rows if r["env"] == env):
            colour = colours[i % len(colours)]
            for k, rec in enumerate(x for x in records if (x["policy"], x["env"], x["label"])
                                    == (row["policy"], env, row["label"])):
                ax.plot([0.0] + [p["wall_s"] for p in rec["curve"]],
                        [0.0] + [p["success_rate"] for p in rec["curve"]], color=colour,
                        alpha=0.8, lw=1.2, label=f"{row['policy']} ({row['label']})" if k == 0 else None)
        for t in THRESHOLDS:
            ax.axhline(t, color="grey", lw=0.6, ls=":")
        ax.set_xlabel("wall time (s), EvalCallback evaluations included")
        ax.set_ylabel("EvalCallback success rate")
        ax.set_title(env, fontsize=10)
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=8)
    return figure_png(fig, header, dpi=110)


# ---------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", default="ppo",
                        help="comma list of the benchmark's policies (ppo, sac, td3, residual-ppo, ...)")
    parser.add_argument("--envs", default="FindPath2Point-v0", help="comma list of env ids")
    parser.add_argument("--tier", default="random", help="the env's scenario (default random)")
    parser.add_argument("--conf-file", action="append", default=[], metavar="ALGO=FILE",
                        help="hyperparameter file of one algorithm (repeatable, also for one "
                             "algorithm: each file is a row; default the packaged "
                             "configs/hyperparams/<algo>.yml)")
    parser.add_argument("--hyperparams", nargs="*", default=[], metavar="ALGO.KEY=VALUE",
                        help="overrides of an algorithm's blocks (probing; see the module docstring)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--timesteps", default="",
                        help="budget: N or KEY=N,... with KEY a policy or an env id (default the YAML's)")
    parser.add_argument("--eval-freq", default="10000",
                        help="EvalCallback period: N or KEY=N,... (KEY a policy or an env id)")
    parser.add_argument("--callback-episodes", type=int, default=50, help="EvalCallback episodes")
    parser.add_argument("--save-freq", default="100000", help="checkpoint period: N or KEY=N,...")
    parser.add_argument("--eval-episodes", type=int, default=500, help="held-out episodes per model")
    parser.add_argument("--runs-dir", default="runs/time_to_success")
    parser.add_argument("--out", default="results/time_to_success",
                        help="report path without suffix (.json, .md, .png are written)")
    parser.add_argument("--no-progress-bar", action="store_true")
    args = parser.parse_args(argv)

    from agents.commands.benchmark import _split
    from agents.sweeps.benchmark.heldout import HELDOUT_SEED
    from agents.sweeps.benchmark.runs import POLICIES, Run
    from agents.sweeps.benchmark.settings import budget, conf_file_label
    from agents.training.loop import one_thread
    from agents.user_input import UserError, at_least, output_dir, parse_key_values
    from findpath_env.records import provenance

    try:
        algos = _split(args.algos, POLICIES, "policy")
        envs = [e.strip() for e in args.envs.split(",") if e.strip()]
        for flag, value in (("--seeds", args.seeds), ("--callback-episodes", args.callback_episodes),
                            ("--eval-episodes", args.eval_episodes)):
            at_least(value, 1, flag)
        conf: dict[str, list[str | None]] = {a: [] for a in algos}
        for item in args.conf_file:
            algo, sep, path = item.partition("=")
            if not sep or algo not in algos or not Path(path).is_file():
                raise UserError(f"--conf-file {item!r} must be ALGO=FILE with ALGO in --algos "
                                f"{algos} and FILE an existing file")
            conf[algo].append(path)
        overrides: dict[str, dict[str, Any]] = {a: {} for a in algos}
        for key, value in parse_key_values(args.hyperparams, "--hyperparams").items():
            algo, sep, name = key.partition(".")
            if not sep or algo not in algos:
                raise UserError(f"--hyperparams {key!r} must be ALGO.KEY with ALGO in --algos {algos}")
            overrides[algo][name] = value
        keys = algos + [e for e in envs if e not in algos]
        timesteps = per_algo(args.timesteps, keys, "--timesteps")
        eval_freq = per_algo(args.eval_freq, keys, "--eval-freq")
        save_freq = per_algo(args.save_freq, keys, "--save-freq")
        runs = output_dir(Path(args.runs_dir), "--runs-dir")
        out = Path(args.out)
        output_dir(out.parent, "--out")
    except UserError as exc:
        print(f"time_to_success: {exc}", file=sys.stderr)
        return 2

    one_thread()
    specs = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for env in envs:
            for policy, given in ((p, c) for p in algos for c in conf[p] or [None]):
                algo = policy.removeprefix("residual-")
                conf_file, label = resolved_conf_file(algo, given, overrides[policy], runs)
                run = Run(policy, env, args.tier, seed)
                spec = {"policy": policy, "env": env, "tier": args.tier, "seed": seed,
                        "timesteps": _pick(timesteps, policy, env) or 0,
                        "eval_freq": _pick(eval_freq, policy, env),
                        "callback_episodes": args.callback_episodes,
                        "save_freq": _pick(save_freq, policy, env), "conf_file": conf_file,
                        "eval_episodes": args.eval_episodes, "label": label,
                        "conf_file_label": conf_file_label(conf_file)}
                spec["budget"] = budget(run, spec)
                specs.append((run, run.dir(runs / label), spec))

    from tqdm.auto import tqdm

    records = []
    bar = tqdm(specs, desc="time to success", unit="run", disable=args.no_progress_bar,
               position=0, dynamic_ncols=True)
    for run, run_dir, spec in bar:
        if (runs / PAUSE_NAME).exists():
            print(f"time_to_success: {runs / PAUSE_NAME} exists: stopping before "
                  f"{spec['label']} {run.policy} {run.env} seed {run.seed}", file=sys.stderr)
            break
        bar.set_postfix_str(f"{spec['label']} {run.policy} {run.env} seed {run.seed}")
        record_file = run_dir / RECORD_NAME
        if record_file.exists():
            record = json.loads(record_file.read_text())
        else:
            resumed = resumable(run_dir) if run_dir.exists() else None
            if run_dir.exists() and resumed is None:  # no clocks to continue: start afresh
                shutil.rmtree(run_dir)
            output_dir(run_dir, "--runs-dir")
            record = run_one(run, run_dir, spec, 1, not args.no_progress_bar, resumed)
        record["conf_file_path"] = spec["conf_file"]
        records.append(record)
        write_all(records, specs, args, out)  # after every run: a partial set is reported too
    return 0


def write_all(records: list[dict], specs: list, args: argparse.Namespace, out: Path) -> None:
    from agents.sweeps.benchmark.heldout import HELDOUT_SEED
    from findpath_env.records import provenance

    groups: dict[tuple, list[dict]] = {}
    for rec in records:
        groups.setdefault((rec["label"], rec["policy"], rec["env"]), []).append(rec)
    rows = [summarize_row(g, args.seeds) for g in groups.values()]
    command = "python benchmarks/time_to_success.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    settings = {"seeds": args.seeds, "first_seed": args.first_seed, "tier": args.tier,
                "eval_freq": args.eval_freq, "callback_episodes": args.callback_episodes,
                "eval_episodes": args.eval_episodes, "heldout_seed": HELDOUT_SEED,
                "runs_planned": len(specs), "runs_done": len(records)}
    write_report(rows, [{k: v for k, v in r.items() if k != "conf_file_path"} for r in records],
                 out, provenance(command), settings)


if __name__ == "__main__":
    sys.exit(main())
