"""The order a run's EvalCallback evaluations are ranked in: success rate first, mean reward to
break ties (not SB3's best mean reward: a shaped return can prefer a checkpoint that succeeds
less). What picks a run's ``best_model.zip`` and the benchmark's committed model.
"""

from __future__ import annotations

import numpy as np


def evaluation_key(success_rate: float, mean_reward: float) -> tuple[float, float]:
    """The order evaluations are ranked in: success rate first (NaN, no ``is_success`` recorded,
    ranks below any rate), mean reward to break ties."""
    return (-np.inf if np.isnan(success_rate) else success_rate, mean_reward)


def best_evaluation(log) -> tuple[int, tuple[float, float]] | None:
    """``(index, key)`` of the best evaluation in an EvalCallback log (``evaluations.npz``'s
    arrays: ``results`` (n_eval, episodes), optional ``successes``) by :func:`evaluation_key`,
    the first of equals (the one the callback saved); None for an empty log."""
    results = np.asarray(log["results"])
    if not len(results):
        return None
    successes = np.asarray(log["successes"]) if "successes" in log else np.empty((0,))
    rewards = results.mean(axis=1)
    rates = successes.mean(axis=1) if successes.size else np.full(len(rewards), np.nan)
    keys = [evaluation_key(float(r), float(m)) for r, m in zip(rates, rewards)]
    best = max(range(len(keys)), key=lambda i: (keys[i], -i))
    return best, keys[best]
