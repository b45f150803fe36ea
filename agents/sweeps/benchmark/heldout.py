"""The held-out evaluation of a benchmark model: its episodes' seeds, the metrics a row keeps of
the committed model, and the per-run cache of the evaluation (``heldout_<episodes>_<seed>.npz``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.evaluate import evaluate, load_table, save_table


#: first reset seed of the held-out episodes (sub-env i of the evaluation gets HELDOUT_SEED + i)
HELDOUT_SEED = 2_000_000
#: the committed model's own held-out metrics in each row (what ``findpath eval`` reproduces)
MODEL_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
                 "time_to_target", "min_clearance", "return")


def heldout_name(episodes: int, seed: int, env_kwargs: dict[str, Any] | None = None,
                 scored_on: str | None = None) -> str:
    """The cache file's name; env options (``--env-kwargs``) and a tier other than the one the
    run was trained on (``--score-tiers``) are part of it."""
    options = "".join(f"_{k}={v}" for k, v in sorted((env_kwargs or {}).items()))
    on = f"_on-{scored_on}" if scored_on else ""
    return f"heldout_{episodes}_{seed}{options}{on}.npz"


def evaluated(path: Path, policy: str, env: str, tier: str, episodes: int, seed: int,
              env_kwargs: dict[str, Any] | None = None, scored_on: str | None = None):
    """``(summary, table)`` of a held-out evaluation cached in ``path``, computed if missing;
    ``env_kwargs`` over the env options the policy brings (``findpath benchmark --env-kwargs``);
    ``scored_on`` names the cache of a run scored on ``tier`` but trained on another."""
    cache = path / heldout_name(episodes, seed, env_kwargs, scored_on)
    if cache.exists():
        return load_table(cache)
    summary, table = evaluate(policy, env, tier, episodes, seed, env_kwargs=env_kwargs or None)
    save_table(cache, summary, table)
    return summary, table
