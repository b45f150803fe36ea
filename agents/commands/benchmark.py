"""``findpath benchmark``: train every baseline, evaluate it on held-out episodes, write the table.

    findpath benchmark --timesteps 30000 --seeds 3 --eval-episodes 500
    findpath benchmark --tiers random,random-hard --address auto      # on a running Ray cluster
    findpath benchmark --local --algos bc,dagger,bc-ppo --seeds 5     # without Ray, one run at a time
    findpath benchmark --local --algos residual-ppo --tiers random-mix --score-tiers random,random-hard

Policies: ``ppo``, ``sac``, ``td3`` from scratch, ``residual-ppo``, ``residual-sac``,
``residual-td3`` on the expert, and ``bc``, ``dagger``, ``bc-ppo`` learnt from it
(:mod:`agents.imitation`); on request SBX's JAX learners ``sbx-sac``, ``sbx-td3``,
``sbx-crossq``, ``sbx-ppo`` (the ``sbx`` extra); on each env and tier (the env's ``scenario``, default ``random``),
``--seeds`` seeds each. Each run's budget is its hyperparameter block's ``n_timesteps`` unless
``--timesteps`` is given (BC and DAgger are sized by epochs and rounds, not steps). Steps:

1. **train** each (policy, env, tier, seed) as one Ray Tune trial
   (:func:`agents.sweeps.benchmark.trial.benchmark_trial`, one CPU, one thread,
   :mod:`agents.sweeps.ray_session`): ``findpath train``'s :func:`agents.training.loop.train` in
   a scratch directory, each SB3 checkpoint reported to Tune as the trial's checkpoint, the
   EvalCallback's success rate as its intermediate result; then the held-out evaluation of its
   ``best_model.zip``. The Tune experiment lives in ``<runs-dir>/tune``: rerunning the same
   command resumes it (``Tuner.restore``), finished trials kept, interrupted ones restarted
   from their last checkpoint. Each trial's final checkpoint (models, EvalCallback log,
   TensorBoard log, held-out table) is copied to ``<runs-dir>/<policy>/<env>/<tier>/seed<k>/``.
   ``--local`` runs the same trials (:func:`agents.sweeps.benchmark.trial.run_trial`) one after
   another in this process into those directories, without Ray: a finished run is kept, an
   interrupted one continues from its last checkpoint, so seeds, policies or tiers can be added
   to a runs directory later (a run trained with other settings is refused, naming them);
2. **evaluate** each run's ``best_model.zip`` (the EvalCallback's evaluation on its own seeds
   with the highest success rate, ties broken by mean reward) on ``--eval-episodes`` held-out
   episodes: reset seeds from :data:`agents.sweeps.benchmark.heldout.HELDOUT_SEED`, disjoint
   from training seeds (``seed + i``, i < n_envs) and EvalCallback seeds (``1e6 + seed + i``);
   the same episodes for every policy, and for the expert's rows (closed loop, and zero-order
   hold);
3. **report**: ``benchmark.json`` (a list of rows, pooled over seeds, with 95 % bootstrap CIs
   and per-seed success rates, and every trial's final Tune result), ``benchmark.md`` (table,
   budgets, wall times) and ``learning_curves_<env>[_<tier>].png`` (EvalCallback success rate vs
   steps, mean over seeds with a bootstrap CI across seeds); each policy/env/tier's model with the
   best EvalCallback evaluation (success rate, then reward) is copied to ``models/<policy>_<env>[_<tier>].zip``; the row's
   ``model_metrics`` are that model's own held-out metrics, which
   ``findpath eval --policy models/<x>.zip --episodes E --seed HELDOUT_SEED`` reproduces exactly;
   ``aggregate.json``/``.md``/``.png`` (:mod:`agents.aggregate`): rliable's IQM, median, mean and
   optimality gap of the per-seed held-out success with stratified bootstrap CIs, and
   performance profiles.

Nothing is tuned on the held-out episodes: hyperparameters live in ``configs/hyperparams``
(``findpath tune`` searches them on the EvalCallback's episodes).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from agents.envs import check_env_id, check_scenario
from agents.imitation import check_block
from agents.model_io import algo_class
from agents.sweeps.benchmark.curves import plot_curves
from agents.sweeps.benchmark.heldout import HELDOUT_SEED
from agents.sweeps.benchmark.local import run_locally
from agents.sweeps.benchmark.ray_sweep import gather, run_sweep, sweep_spec
from agents.sweeps.benchmark.report import report_rows, write_aggregate_report
from agents.sweeps.benchmark.runs import (
    DEFAULT_POLICIES, DEFAULT_TIER, ENVS, POLICIES, Run, resolve_tier,
)
from agents.sweeps.benchmark.settings import check_hyperparameters, conf_file_label
from agents.sweeps.benchmark.tables import write_markdown
from agents.sweeps.ray_session import (
    add_address_argument, ray_session, require_sweep, restorable_experiment,
)
from agents.sweeps.sweep_dir import claim_sweep_dir
from agents.training.hyperparams import check_values, resolve_config
from agents.user_input import UserError, at_least, output_dir, parse_key_values
from findpath_env.records import atomic_write, provenance


def _split(value: str, allowed: tuple[str, ...], what: str) -> list[str]:
    items = [v.strip() for v in value.split(",") if v.strip()]
    bad = [v for v in items if v not in allowed]
    if bad or not items:
        raise UserError(f"unknown {what} {bad or value!r}; choose from {list(allowed)}")
    return items


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algos", default=",".join(DEFAULT_POLICIES),
                        help=f"comma list of {', '.join(POLICIES)} (default: all but the sbx-* "
                             "ones, which need the 'sbx' extra)")
    parser.add_argument("--envs", default=",".join(ENVS), help="comma list of env ids")
    parser.add_argument("--env-kwargs", nargs="+", metavar="K=V", default=None,
                        help="env options of every run, values read as YAML (FindPathNPoint-v0: "
                             "num_objects=4 dim=3); recorded in each run's config.yml and model")
    parser.add_argument("--tiers", default=DEFAULT_TIER,
                        help="comma list of scenarios each env is trained and evaluated on "
                             f"(default {DEFAULT_TIER})")
    parser.add_argument("--score-tiers", default=None,
                        help="comma list of scenarios every run is scored on instead of the one it "
                             "was trained on: a policy trained on a mixture of tiers "
                             "(--tiers random-mix) scored on each (random,random-hard)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1 per policy, env and tier")
    parser.add_argument("--timesteps", type=int, default=0, help="env steps per run (0: YAML n_timesteps)")
    parser.add_argument("--eval-episodes", type=int, default=500, help="held-out episodes per model")
    parser.add_argument("--eval-freq", type=int, default=20_000, help="EvalCallback period (env steps)")
    parser.add_argument("--callback-episodes", type=int, default=8, help="EvalCallback episodes")
    parser.add_argument("--save-freq", type=int, default=50_000, help="checkpoint period (env steps)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="at most this many trials at once (default: one per CPU of the cluster)")
    add_address_argument(parser)
    parser.add_argument("--conf-file", default=None,
                        help="hyperparameter YAML for every RL policy instead of the packaged "
                             "configs/hyperparams/<algo>.yml (recorded in the report; finished "
                             "runs must have been trained with it)")
    parser.add_argument("--out", default="results", help="where benchmark.json/.md and models/ go")
    parser.add_argument("--report-only", action="store_true",
                        help="write the report from the finished runs in --runs-dir (trained by "
                             "'findpath train' into <runs-dir>/<policy>/<env>/<tier>/seed<k>, or "
                             "copied from a cluster) without starting Ray")
    parser.add_argument("--local", action="store_true",
                        help="train the missing runs one after another in this process, without "
                             "Ray (a rerun continues; seeds, policies and tiers can be added "
                             "later), then report")
    parser.add_argument("--no-progress-bar", action="store_true", help="--local: no progress bar")
    parser.add_argument("--runs-dir", default=None,
                        help="the sweep: Tune experiment and runs (default <out>/../runs/benchmark); "
                             "on a multi-node cluster a directory every node mounts")


def check_arguments(args: argparse.Namespace) -> None:
    """Every flag checked before anything is started or written (lists parsed in place)."""
    args.algos = _split(args.algos, POLICIES, "policy")
    args.envs = [e.strip() for e in args.envs.split(",") if e.strip()]
    args.env_kwargs = parse_key_values(getattr(args, "env_kwargs", None), "--env-kwargs")
    args.tiers = [resolve_tier(t.strip()) for t in args.tiers.split(",") if t.strip()]
    score = getattr(args, "score_tiers", None)
    args.score_tiers = [resolve_tier(t.strip()) for t in score.split(",") if t.strip()] \
        if score is not None else None
    if not args.envs or not args.tiers or args.score_tiers == []:
        raise UserError("--envs, --tiers and --score-tiers need at least one entry each")
    for env in args.envs:
        check_env_id(env)
        for tier in args.tiers + (args.score_tiers or []):
            check_scenario(env, tier, args.env_kwargs)
    for flag, value, minimum in (("--seeds", args.seeds, 1), ("--eval-episodes", args.eval_episodes, 1),
                                 ("--timesteps", args.timesteps, 0), ("--eval-freq", args.eval_freq, 1),
                                 ("--callback-episodes", args.callback_episodes, 1),
                                 ("--save-freq", args.save_freq, 1)):
        at_least(value, minimum, flag)
    if args.jobs is not None:
        at_least(args.jobs, 1, "--jobs")
    if args.conf_file:
        args.conf_file = str(Path(args.conf_file).resolve())  # trials run in other directories
    for policy in args.algos:
        for env in args.envs:
            run = Run(policy, env, DEFAULT_TIER, 0)
            if run.imitation:
                check_block(resolve_config("bc", env, False, None, {}))
            else:
                algo_class(run.algo)  # an SBX policy without the 'sbx' extra: one line
                check_values(resolve_config(run.algo, env, run.residual, args.conf_file, {}))


def run(args: argparse.Namespace) -> int:
    if args.local and (args.report_only or args.address):
        raise UserError("--local trains here without Ray: not with --report-only or --address")
    if not (args.report_only or args.local):
        require_sweep("benchmark")
    check_arguments(args)
    out = output_dir(args.out)
    runs = Path(args.runs_dir) if args.runs_dir else out.parent / "runs" / "benchmark"
    output_dir(runs, "--runs-dir", create=False)
    runs_list = [Run(p, e, t, s) for e in args.envs for t in args.tiers for p in args.algos
                 for s in range(args.seeds)]
    start = time.perf_counter()
    if args.report_only:
        missing = [str(r.dir(runs)) for r in runs_list if not (r.dir(runs) / "final_model.zip").exists()]
        if missing:
            raise UserError(f"--report-only: {len(missing)} run(s) not finished (no final_model.zip): "
                            f"{', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}")
        for r in runs_list:
            check_hyperparameters(r, r.dir(runs), args.conf_file, args.env_kwargs)
        output_dir(out / "models")
        trials: list[dict[str, Any]] = []
    elif args.local:
        output_dir(out / "models")
        trials = run_locally(runs_list, runs, args)
    else:
        resuming = claim_sweep_dir(runs, "benchmark", sweep_spec(args), "--runs-dir")
        restorable = restorable_experiment(runs / "tune", resuming)
        output_dir(out / "models")
        with ray_session(args.address):
            results = run_sweep(args, runs, restorable)
        trials = gather(results, runs)
    rows, curves = report_rows(runs_list, runs, out, args)
    command = "findpath benchmark " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    header = provenance(command)
    budget = {"timesteps": args.timesteps, "seeds": args.seeds, "tiers": args.tiers,
              "eval_episodes": args.eval_episodes, "heldout_seed": HELDOUT_SEED,
              "trials": len(trials), "wall_time_s": time.perf_counter() - start,
              "conf_file": conf_file_label(args.conf_file), "env_kwargs": args.env_kwargs,
              "score_tiers": args.score_tiers}
    pngs = plot_curves(curves, out, args.envs, args.tiers, header)
    atomic_write(out / "benchmark.json", json.dumps(
        {"provenance": header, "budget": budget, "rows": rows,
         "learning_curves": {f"{p}/{e}/{t}": c for (p, e, t), c in curves.items()},
         "trials": trials, "tune_experiment": str(runs / "tune")}, indent=1))
    write_markdown(rows, out, header, budget, pngs)
    print(f"benchmark: {len(trials)} trials, {len(rows)} rows -> {out / 'benchmark.json'}, "
          f"{out / 'benchmark.md'}")
    write_aggregate_report(out, command)
    return 0
