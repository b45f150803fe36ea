"""The benchmark without Ray (``--local``): the same trials one after another in this process,
finished runs checked and kept, an interrupted one continued from its last checkpoint.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from agents.sweeps.benchmark.heldout import MODEL_METRICS
from agents.sweeps.benchmark.runs import Run
from agents.sweeps.benchmark.settings import check_settings
from agents.sweeps.benchmark.trial import drop_resume_state, run_trial
from agents.training.loop import one_thread
from agents.user_input import output_dir


def run_locally(runs_list: list[Run], runs: Path, args: argparse.Namespace) -> list[dict[str, Any]]:
    """Every run of ``runs_list`` through :func:`run_trial` in this process, in order (finished
    ones only checked and evaluated): the trials' records for ``benchmark.json``."""
    # torch and numba on one thread each, as in a Tune trial; numba's by call, not by
    # NUMBA_NUM_THREADS (numba refuses a changed variable once its thread pool runs)
    one_thread()
    spec = {"timesteps": args.timesteps, "eval_freq": args.eval_freq,
            "callback_episodes": args.callback_episodes, "save_freq": args.save_freq,
            "conf_file": args.conf_file, "eval_episodes": args.eval_episodes,
            "env_kwargs": getattr(args, "env_kwargs", None) or {}}
    for run in runs_list:  # every setting checked before the first (long) run starts
        if (run.dir(runs) / "final_model.zip").exists():
            check_settings(run, run.dir(runs), spec)
    records = []
    bar = tqdm(runs_list, desc="benchmark runs", unit="run", disable=args.no_progress_bar)
    for run in bar:
        bar.set_postfix_str(f"{run.policy} {run.env} {run.tier} seed {run.seed}")
        run_dir = output_dir(run.dir(runs), "--runs-dir")
        start = time.perf_counter()
        summary = run_trial({**spec, "policy": run.policy, "env": run.env, "tier": run.tier,
                             "seed": run.seed}, run_dir)
        drop_resume_state(run_dir)
        records.append({"policy": run.policy, "env": run.env, "tier": run.tier, "seed": run.seed,
                        "run_dir": str(run_dir), "result": {
                            **{f"heldout_{m}": summary[m] for m in MODEL_METRICS},
                            "wall_time_s": time.perf_counter() - start}})
    return records
