"""A run folder's model files: the ``findpath.json`` of its models, complete checkpoints (files
first, the ``checkpoint.json`` pointer last) and the training wall time over resumed segments.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.model_io import save_model, save_replay_buffer, save_vecnormalize
from agents.run_config import RunConfig
from agents.training.sb3_env import env_options
from findpath_env.records import atomic_path


def model_meta(config: RunConfig) -> dict[str, Any]:
    """The ``findpath.json`` of a model trained with ``config`` (:mod:`agents.model_io`)."""
    meta = {"algo": config.algo, "env": config.env, "scenario": config.scenario,
            "residual": config.residual, "env_options": env_options(config, deployed=True),
            "seed": config.seed}
    if config.hyperparams.get("shared_policy"):  # one policy per object (agents.shared_policy)
        meta["shared_policy"] = True
    if config.warm_start:  # bc-ppo: the BC model PPO started from
        meta["warm_start"] = dict(config.warm_start)
    return meta


def save_checkpoint(model, out: Path, config: RunConfig, vecnorm) -> None:
    """A complete checkpoint: files first, the ``checkpoint.json`` pointer last."""
    steps = int(model.num_timesteps)
    ckpt = out / "checkpoints"
    entry: dict[str, Any] = {"timesteps": steps, "model": f"checkpoints/model_{steps}.zip"}
    save_model(model, out / entry["model"], model_meta(config), vecnorm)
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        entry["replay_buffer"] = f"checkpoints/replay_buffer_{steps}.npz"
        save_replay_buffer(model.replay_buffer, out / entry["replay_buffer"])
    if vecnorm is not None:
        entry["vecnormalize"] = f"checkpoints/vecnormalize_{steps}.npz"
        save_vecnormalize(vecnorm, out / entry["vecnormalize"])
    with atomic_path(out / "checkpoint.json") as tmp:
        tmp.write_text(json.dumps(entry, indent=1))
    keep = set(entry.values())
    for old in ckpt.iterdir():
        if f"checkpoints/{old.name}" not in keep and not old.name.startswith("."):
            old.unlink(missing_ok=True)


def record_wall_time(out: Path, seconds: float) -> None:
    """Accumulate training wall time over resumed segments in ``wall_time.json``."""
    path = out / "wall_time.json"
    total = json.loads(path.read_text())["seconds"] if path.exists() else 0.0
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps({"seconds": total + seconds}))
