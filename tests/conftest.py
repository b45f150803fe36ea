"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

from agents.cli import main

#: a PPO run small enough for a test (seconds)
PPO_SMOKE = ("n_steps=32", "batch_size=32", "n_epochs=1")


def train_smoke_point_model(out: Path, *hyperparams: str) -> Path:
    """``findpath train`` of a 64-step PPO on FindPath2Point-v0 into ``out``; its final model."""
    assert main(["train", "--algo", "ppo", "--env", "FindPath2Point-v0", "-n", "64", "--n-envs",
                 "2", "--eval-freq", "64", "--eval-episodes", "1", "--out", str(out),
                 "--no-progress-bar", "--hyperparams", *PPO_SMOKE, *hyperparams]) == 0
    return out / "final_model.zip"
