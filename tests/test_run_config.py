"""RunConfig: the typed, frozen run configuration, its config.yml form and its errors."""

import dataclasses
import json
import pickle

import pytest
import yaml

from agents.run_config import RunConfig
from agents.training.configure import read_config, write_config
from agents.user_input import UserError

#: a config.yml as findpath wrote it before RunConfig (a run of findpath benchmark --runs-dir)
OLD_CONFIG = """\
algo: ppo
env: FindPath2Arm-v0
scenario: null
seed: 0
residual: false
n_envs: 8
n_timesteps: 1500000
eval_freq: 50000
eval_episodes: 50
save_freq: 50000
device: cpu
hyperparams:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  normalize: dict(norm_obs=True, norm_reward=True)
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0)
command: findpath train --out runs/ent/ppo/FindPath2Arm-v0/random/seed0 --no-progress-bar
  --algo ppo --env FindPath2Arm-v0 --seed 0 --eval-freq 50000 --eval-episodes 50 --save-freq
  50000
"""


def old_run(tmp_path, text=OLD_CONFIG):
    (tmp_path / "config.yml").write_text(text)
    (tmp_path / "checkpoint.json").write_text(json.dumps({"timesteps": 0, "model": "m.zip"}))
    return tmp_path


def config(**changes):
    return RunConfig.from_dict({**yaml.safe_load(OLD_CONFIG), **changes})


def test_an_old_run_folder_reads_and_writes_back_the_same_file(tmp_path):
    cfg = read_config(old_run(tmp_path))
    assert cfg.algo == "ppo" and cfg.n_envs == 8 and cfg.scenario is None and cfg.warm_start is None
    assert cfg.hyperparams["policy_kwargs"] == "dict(net_arch=[64, 64], log_std_init=-1.0)"
    out = tmp_path / "again"
    out.mkdir()
    write_config(cfg, out)
    assert yaml.safe_load((out / "config.yml").read_text()) == yaml.safe_load(OLD_CONFIG)
    assert list(yaml.safe_load((out / "config.yml").read_text())) == list(yaml.safe_load(OLD_CONFIG))


def test_warm_start_round_trips_and_pickles():
    cfg = config(warm_start={"model": "runs/x/bc/final_model.zip", "log_std": -1.0})
    assert RunConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.to_dict()["warm_start"] == {"model": "runs/x/bc/final_model.zip", "log_std": -1.0}
    assert pickle.loads(pickle.dumps(cfg)) == cfg  # Ray and multiprocessing may pickle it


def test_frozen_and_independent_of_its_source():
    source = yaml.safe_load(OLD_CONFIG)
    cfg = RunConfig.from_dict(source)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.n_envs = 2
    with pytest.raises(TypeError):
        cfg.hyperparams["n_steps"] = 1
    source["hyperparams"]["n_steps"] = 1
    assert cfg.hyperparams["n_steps"] == 256
    longer = cfg.replace(n_timesteps=3_000_000)
    assert longer.n_timesteps == 3_000_000 and cfg.n_timesteps == 1_500_000


@pytest.mark.parametrize("field, value, fragment", [
    ("algo", "dqn", "algo must be one of ['ppo', 'sac', 'td3', 'a2c', 'sbx-sac', 'sbx-td3', "
                    "'sbx-crossq', 'sbx-ppo']"),
    ("env", "", "env must be an env id"),
    ("scenario", 3, "scenario must be null (random) or a scenario name"),
    ("seed", -1, "seed must be an integer >= 0"),
    ("seed", 1.5, "seed must be an integer >= 0"),
    ("residual", "yes", "residual must be true or false"),
    ("n_envs", 0, "n_envs must be an integer >= 1"),
    ("n_timesteps", True, "n_timesteps must be an integer >= 1"),
    ("eval_freq", "10", "eval_freq must be an integer >= 1"),
    ("eval_episodes", -5, "eval_episodes must be an integer >= 1"),
    ("save_freq", 2.0, "save_freq must be an integer >= 1"),
    ("device", None, "device must be a torch device name"),
    ("hyperparams", [1, 2], "hyperparams must be a mapping"),
    ("command", 7, "command must be a string"),
    ("warm_start", {"log_std": 0.0}, "warm_start must be null or {model: PATH"),
])
def test_bad_fields_are_named(tmp_path, field, value, fragment):
    data = {**yaml.safe_load(OLD_CONFIG), field: value}
    with pytest.raises(UserError, match="config.yml") as err:
        read_config(old_run(tmp_path, yaml.safe_dump(data, sort_keys=False)))
    assert f"run config {fragment}" in str(err.value)


def test_missing_and_unknown_keys_are_named(tmp_path):
    data = yaml.safe_load(OLD_CONFIG)
    del data["n_envs"]
    data["n_env"] = 8
    with pytest.raises(UserError, match=r"missing \['n_envs'\]; unknown \['n_env'\]"):
        read_config(old_run(tmp_path, yaml.safe_dump(data)))
    with pytest.raises(UserError, match="must be a mapping of run settings, got list"):
        read_config(old_run(tmp_path, "- algo\n"))
