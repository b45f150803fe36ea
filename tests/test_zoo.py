"""rl-baselines3-zoo runs unchanged on the packaged hyperparameter files, and findpath evaluates
what it trains."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from agents.cli import main
from agents.model_io import ALGO_NAMES, algo_class
from agents.training.hyperparams import RESIDUAL_KEY
from findpath_env.scenario import config_dir

ROOT = Path(__file__).resolve().parents[1]
#: keys rl-baselines3-zoo's ExperimentManager consumes itself (the rest go to the algorithm)
ZOO_KEYS = {"n_timesteps", "policy", "n_envs", "normalize", "env_wrapper", "vec_env_wrapper",
            "frame_stack", "callback", "noise_type", "noise_std", "env_kwargs", "monitor_kwargs",
            "normalize_kwargs"}
TINY = ["-params", "n_envs:2", "n_steps:32", "batch_size:32", "n_epochs:1"]


def zoo(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("algo", ALGO_NAMES)
def test_env_blocks_hold_only_keys_zoo_understands(algo):
    """What zoo passes on to the algorithm must be a constructor argument of it; findpath's own
    keys sit under the top-level ``residual:`` key, which zoo never reads."""
    table = yaml.safe_load((config_dir() / "hyperparams" / f"{algo}.yml").read_text())
    allowed = ZOO_KEYS | set(inspect.signature(algo_class(algo).__init__).parameters)
    env_ids = [k for k in table if k != RESIDUAL_KEY]
    assert env_ids == ["FindPath2Point-v0", "FindPath2Arm-v0"] + \
        (["FindPathNPoint-v0"] if algo == "ppo" else [])
    for env_id in env_ids:
        assert set(table[env_id]) <= allowed, (env_id, set(table[env_id]) - allowed)
    assert set(table[RESIDUAL_KEY]) == set(env_ids)


def test_zoo_trains_and_enjoys_on_the_packaged_yaml_and_findpath_evaluates_it(tmp_path, capsys):
    conf = config_dir() / "hyperparams" / "ppo.yml"
    logs = tmp_path / "logs"
    trained = zoo(["rl_zoo3.train", "--algo", "ppo", "--env", "FindPath2Point-v0",
                   "--gym-packages", "findpath_env", "--conf-file", str(conf), "-n", "64",
                   "-f", str(logs), "--eval-freq", "-1", "--save-freq", "-1", "--num-threads",
                   "1", "--seed", "0", *TINY], tmp_path)
    assert trained.returncode == 0, trained.stderr[-2000:]
    run = logs / "ppo" / "FindPath2Point-v0_1"
    assert (run / "FindPath2Point-v0.zip").is_file()
    enjoyed = zoo(["rl_zoo3.enjoy", "--algo", "ppo", "--env", "FindPath2Point-v0",
                   "--gym-packages", "findpath_env", "-f", str(logs), "--exp-id", "1", "-n", "20",
                   "--no-render", "--deterministic"], tmp_path)
    assert enjoyed.returncode == 0, enjoyed.stderr[-2000:]
    # the zoo's run folder: algorithm, env and VecNormalize statistics from its files (no pickle
    # un-pickled beyond allow-listed numpy/SB3 records)
    capsys.readouterr()
    assert main(["eval", "--policy", str(run), "--episodes", "2", "--json",
                 "--no-progress-bar"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["env"] == "FindPath2Point-v0" and summary["episodes"] == 2


def test_residual_overrides_inside_an_env_block_are_rejected(tmp_path, capsys):
    conf = tmp_path / "old.yml"
    conf.write_text("FindPath2Point-v0:\n  n_timesteps: 64\n  residual:\n    residual_scale: 0.1\n")
    capsys.readouterr()
    assert main(["train", "--algo", "ppo", "--env", "FindPath2Point-v0", "--conf-file", str(conf),
                 "--out", str(tmp_path / "run")]) == 2
    assert "top-level key 'residual:'" in capsys.readouterr().err
