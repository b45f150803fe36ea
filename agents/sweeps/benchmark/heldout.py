"""The held-out evaluation of a benchmark model: its episodes' seeds, the metrics a row keeps of
the committed model, and the per-run cache of the evaluation (``heldout_<episodes>_<seed>.npz``).
"""

from __future__ import annotations

from pathlib import Path

from agents.evaluate import evaluate, load_table, save_table


#: first reset seed of the held-out episodes (sub-env i of the evaluation gets HELDOUT_SEED + i)
HELDOUT_SEED = 2_000_000
#: the committed model's own held-out metrics in each row (what ``findpath eval`` reproduces)
MODEL_METRICS = ("success_rate", "collision_rate", "violation_rate", "trap_rate", "timeout_rate",
                 "time_to_target", "min_clearance", "return")


def heldout_name(episodes: int, seed: int, env_kwargs: dict[str, Any] | None = None) -> str:
    """The cache file's name; env options (``--env-kwargs``) are part of it."""
    options = "".join(f"_{k}={v}" for k, v in sorted((env_kwargs or {}).items()))
    return f"heldout_{episodes}_{seed}{options}.npz"


def evaluated(path: Path, policy: str, env: str, tier: str, episodes: int, seed: int,
              env_kwargs: dict[str, Any] | None = None):
    """``(summary, table)`` of a held-out evaluation cached in ``path``, computed if missing;
    ``env_kwargs`` over the env options the policy brings (``findpath benchmark --env-kwargs``)."""
    cache = path / heldout_name(episodes, seed, env_kwargs)
    if cache.exists():
        return load_table(cache)
    summary, table = evaluate(policy, env, tier, episodes, seed, env_kwargs=env_kwargs or None)
    save_table(cache, summary, table)
    return summary, table
