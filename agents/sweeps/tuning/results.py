"""``findpath tune``'s outputs: each trial's record, the best complete trial (most successes,
then highest mean reward), its block as ``<out>/<algo>.yml`` in the zoo's layout and every
trial in ``<out>/trials.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import yaml

from agents.sweeps.tuning.space import trial_block
from agents.sweeps.tuning.trial import METRIC
from agents.user_input import UserError
from findpath_env.records import atomic_write, provenance


def record(number: int, state: str, params: dict, latest: dict[str, Any]) -> dict[str, Any]:
    return {"number": number, "state": state, "params": params,
            "timesteps": latest.get("timesteps"), METRIC: latest.get(METRIC),
            "mean_reward": latest.get("mean_reward")}


def best_record(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The complete trial with the highest success rate, then mean reward (a
    :class:`UserError` if no trial completed)."""
    def key(r: dict[str, Any]) -> tuple[float, float]:
        def num(v):
            return v if isinstance(v, (int, float)) and not math.isnan(v) else -math.inf
        return num(r[METRIC]), num(r["mean_reward"])

    complete = [r for r in records if r["state"] == "COMPLETE"]
    if not complete:
        states = sorted({r["state"] for r in records})
        raise UserError(f"no trial completed ({len(records)} trials, states {states}); "
                        "see trials.json, raise --trials or --budget")
    return max(complete, key=key)


def write_outputs(settings: dict[str, Any], out: Path, records: list[dict[str, Any]],
                  command: str) -> Path:
    """``<out>/<algo>.yml`` (the best trial's block, zoo layout) and ``<out>/trials.json``."""
    import optuna

    best = best_record(records)
    block = trial_block(settings, optuna.trial.FixedTrial(best["params"]))
    header = provenance(command)
    note = (f"# {command}\n# best of {len(records)} trials: trial {best['number']}, success rate "
            f"{best[METRIC]} (mean reward {best['mean_reward']}) after {best['timesteps']} steps "
            f"on the EvalCallback's episodes\n# commit {header.get('commit')}\n")
    path = out / f"{settings['algo']}.yml"
    atomic_write(path, note + yaml.safe_dump({settings["env"]: block}, sort_keys=False, width=1 << 16))
    atomic_write(out / "trials.json", json.dumps(
        {"provenance": header, "settings": {k: v for k, v in settings.items() if k != "base"},
         "best": best, "trials": records}, indent=1))
    return path
