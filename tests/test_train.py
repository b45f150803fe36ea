"""findpath train at smoke size: every algorithm trains, saves and evaluates; resume continues."""

import argparse
import json
import os
import signal
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
import yaml

from agents.cli import main
from agents.evaluate import evaluate
from agents.metrics import OUTCOMES
from agents.model_io import META_NAME, load_model
from conftest import one_line_error, trained_and_deployed_envs

#: per algorithm: overrides that make a run take about a second
SMOKE = {
    "ppo": ["n_steps=64", "batch_size=64", "n_epochs=1"],
    "a2c": ["n_steps=8"],
    "sac": ["learning_starts=64", "batch_size=32", "buffer_size=2000"],
    "td3": ["learning_starts=64", "batch_size=32", "buffer_size=2000"],
}


def train(tmp_path, algo, *extra, env="FindPath2Point-v0", steps=256, flags=(), name=None):
    out = tmp_path / (name or f"{algo}_run")
    code = main(["train", "--algo", algo, "--env", env, "-n", str(steps), "--n-envs", "2", *flags,
                 "--eval-freq", "128", "--eval-episodes", "1", "--out", str(out),
                 "--no-progress-bar", "--hyperparams", *SMOKE[algo], *extra])
    assert code == 0
    return out


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "a2c"])
def test_train_and_evaluate_every_algorithm(tmp_path, algo, capsys):
    out = train(tmp_path, algo)
    for name in ("final_model.zip", "best_model.zip", "config.yml", "evaluations.npz"):
        assert (out / name).is_file(), name
    assert any((out / "tb").iterdir())
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["algo"] == algo and config["n_envs"] == 2
    model, meta = load_model(out / "final_model.zip")
    assert model.num_timesteps >= 256 and meta["algo"] == algo and meta["residual"] is False
    assert meta["obs_normalization"] is not None  # normalize: true in every findpath config
    with np.load(out / "evaluations.npz") as log:
        assert log["timesteps"].tolist()[:2] == [128, 256]
        assert log["successes"].shape[0] == len(log["timesteps"])  # EvalCallback saw is_success
    capsys.readouterr()
    assert main(["eval", "--policy", str(out / "final_model.zip"), "--env", "FindPath2Point-v0",
                 "--episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    summary, _ = evaluate(str(out / "final_model.zip"), "FindPath2Point-v0", None, 2, 0)
    assert result == json.loads(json.dumps(summary))  # the CLI reports what the API computes
    assert result["episodes"] == 2
    assert sum(result[f"{outcome}_rate"] for outcome in OUTCOMES) == pytest.approx(1.0)
    # 256 steps from scratch: no success (from-scratch agents do not solve the task in 256 steps: the leaderboard's budgets)
    assert result["success_rate"] == 0.0 and result["time_to_target"] is None


def test_train_env_kwargs_shape_the_training_envs_only(tmp_path, capsys):
    """``configs/hyperparams/ppo_fast.yml`` trains the points on ``random-plus-anywhere``
    (``train_env_kwargs``): the training envs start from it, the EvalCallback's env and the model
    file keep the run's tier, so ``findpath eval`` and the benchmark score the default tier."""
    from agents.model_io import read_meta
    from agents.training.sb3_env import env_options
    from findpath_env.scenario import config_dir

    conf = config_dir() / "hyperparams" / "ppo_fast.yml"
    out = train(tmp_path, "ppo", "n_envs=2", flags=("--conf-file", str(conf), "--scenario", "random"))
    assert "training envs: {'scenario': 'random-plus-anywhere'}" in capsys.readouterr().out
    assert read_meta(out / "best_model.zip")["env_options"]["scenario"] == "random"
    with trained_and_deployed_envs(out) as (config, trained, deployed):
        assert env_options(config)["scenario"] == "random-plus-anywhere"
        assert env_options(config, deployed=True)["scenario"] == "random"
        assert trained.get_attr("random_scenario")[0].name == "point_random-plus-anywhere"
        assert deployed.get_attr("random_scenario")[0].name == "point_random"
    # not a mapping: one line naming the key, no run
    one_line_error(capsys, ["train", "--algo", "ppo", "-n", "64", "--hyperparams",
                            "train_env_kwargs=anywhere", "--out", str(tmp_path / "bad"),
                            "--no-progress-bar"],
                   "hyperparameter train_env_kwargs must be a mapping")
    assert not (tmp_path / "bad").exists()


def test_init_policy_starts_from_a_trained_policy(tmp_path, capsys):
    """``init_policy`` (a curriculum's next stage) starts the run at the named model's policy:
    with a negligible learning rate the second run's policy is the first's, ``{seed}`` picks the
    run's own seed's model, and a missing file is one line naming the key, before any run."""
    seed = ("--seed", "3")
    first = train(tmp_path, "ppo", steps=128, flags=seed, name="seed3")
    second = train(tmp_path, "ppo", "learning_rate=1.0e-12",
                   f"init_policy={tmp_path}/seed{{seed}}/final_model.zip", steps=128, flags=seed,
                   name="next")
    fresh = train(tmp_path, "ppo", "learning_rate=1.0e-12", steps=128, flags=seed, name="fresh")
    started, continued, untrained = (load_model(out / "final_model.zip")[0]
                                     for out in (first, second, fresh))
    a, b, c = (m.policy.state_dict() for m in (started, continued, untrained))
    for name in a:
        np.testing.assert_allclose(b[name].numpy(), a[name].numpy(), atol=1e-6, err_msg=name)
    assert any(not np.allclose(c[name].numpy(), a[name].numpy(), atol=1e-6) for name in a)
    one_line_error(capsys, ["train", "--algo", "ppo", "-n", "64", "--seed", "4", "--hyperparams",
                            f"init_policy={tmp_path}/seed{{seed}}/final_model.zip",
                            "--out", str(tmp_path / "bad"), "--no-progress-bar"],
                   "hyperparameter init_policy: no model file at", "seed4")
    assert not (tmp_path / "bad").exists()


def test_residual_training_records_its_mode(tmp_path, capsys):
    out = train(tmp_path, "td3", "critic_warmup=128", env="FindPath2Arm-v0", steps=128,
                flags=["--residual", "--scenario", "example3"])
    _, meta = load_model(out / "final_model.zip")
    assert meta["residual"] is True and meta["env_options"]["expert_in_the_loop"] is True
    assert meta["env_options"]["residual_scale"] == 0.3  # from the YAML's residual block
    assert meta["env_options"]["scenario"] == "example3"
    capsys.readouterr()
    # evaluation rebuilds the residual env from the file: a (near) expert on example 3
    assert main(["eval", "--policy", str(out / "final_model.zip"), "--env", "FindPath2Arm-v0",
                 "--scenario", "example3", "--episodes", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["scenario"] == "example3"


def test_residual_training_starts_at_the_expert(tmp_path):
    """Through ``train()``: the first actions residual TD3 takes (no exploration noise) are exactly
    zero, i.e. the expert itself, because the actor starts zero-initialised."""
    from agents.training.configure import build_config
    from agents.commands.train import add_arguments
    from agents.training.loop import train as train_run

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    steps_per_env, n_envs = 8, 2  # one rollout of train_freq env steps before any gradient step
    args = parser.parse_args([
        "--algo", "td3", "--env", "FindPath2Point-v0", "--scenario", "example1", "--residual",
        "-n", str(4 * steps_per_env * n_envs), "--n-envs", str(n_envs), "--eval-freq", "1000",
        "--eval-episodes", "1", "--hyperparams", *SMOKE["td3"], f"train_freq={steps_per_env}",
        "learning_starts=0", "noise_std=0.0", "critic_warmup=0"])  # act, then learn at once
    model = train_run(build_config(args), tmp_path, progress_bar=False)
    buffer = model.replay_buffer
    first = buffer.actions[:steps_per_env]  # (steps, n_envs, 4), before the first update
    assert first.shape == (steps_per_env, n_envs, 4) and np.all(first == 0.0)
    # and the actor does learn: after the first updates it leaves the expert
    assert buffer.pos == 4 * steps_per_env and np.any(buffer.actions[:buffer.pos] != 0.0)


def test_models_carry_their_metadata_inside_the_zip(tmp_path):
    out = train(tmp_path, "ppo")
    with zipfile.ZipFile(out / "best_model.zip") as zf:
        meta = json.loads(zf.read(META_NAME))
    assert meta["env"] == "FindPath2Point-v0" and "num_timesteps" in meta


def test_resume_after_sigkill_continues_the_step_count(tmp_path):
    out = tmp_path / "killed"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "agents.cli", "train", "--algo", "sac", "--env",
           "FindPath2Point-v0", "-n", "3000", "--n-envs", "2", "--save-freq", "200",
           "--eval-freq", "100000", "--eval-episodes", "1", "--out", str(out), "--no-progress-bar",
           "--hyperparams", "learning_starts=64", "batch_size=32", "train_freq=1",
           "gradient_steps=1"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    pointer = out / "checkpoint.json"
    deadline = time.time() + 120
    while not pointer.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert pointer.exists(), proc.stderr.read().decode() if proc.poll() is not None else "timeout"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = json.loads(pointer.read_text())["timesteps"]
    assert 0 < killed_at < 3000 and not (out / "final_model.zip").exists()
    assert "replay_buffer" in json.loads(pointer.read_text())
    done = subprocess.run([sys.executable, "-m", "agents.cli", "train", "--resume", "--out",
                           str(out), "--no-progress-bar"], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    model, meta = load_model(out / "final_model.zip")
    assert model.num_timesteps == meta["num_timesteps"] == 3000
    ckpt = json.loads(pointer.read_text())
    assert ckpt["timesteps"] > killed_at
    # the replay buffer continued too: it holds the transitions since step 0 (2 envs per row),
    # but for the one being stored when each checkpoint was taken (SB3 calls callbacks first)
    with np.load(out / ckpt["replay_buffer"], allow_pickle=False) as buffer:
        assert int(buffer["pos"]) == ckpt["timesteps"] // 2 - 2
    # the TensorBoard run continued in place instead of starting a new one
    assert [p.name for p in (out / "tb").iterdir()] == ["run_1"]


def test_best_evaluation_ranks_success_before_reward():
    from agents.training.selection import best_evaluation, evaluation_key

    log = {"results": np.array([[30.0, 30.0], [10.0, 12.0], [11.0, 11.0], [50.0, 50.0]]),
           "successes": np.array([[0, 1], [1, 1], [1, 1], [0, 0]], dtype=float)}
    # the highest mean reward (50) succeeds nowhere; of the two at 100 % the first (11) is kept
    assert best_evaluation(log) == (1, (1.0, 11.0))
    assert best_evaluation({"results": np.zeros((0, 2))}) is None
    # without is_success the reward alone ranks; NaN (no rate) ranks below any rate
    assert best_evaluation({"results": log["results"]}) == (3, (-np.inf, 50.0))
    assert evaluation_key(float("nan"), 1e9) < evaluation_key(0.0, -1e9)


def test_best_model_is_saved_at_the_most_successful_evaluation(tmp_path, monkeypatch):
    """The run's best_model.zip follows the success rate, not SB3's best mean reward, and a
    resumed callback keeps the best of the log it continues."""
    import gymnasium as gym
    from stable_baselines3.common.callbacks import EvalCallback

    from agents.training.callbacks import RunEvalCallback

    script = iter([(0.5, 10.0), (0.8, 5.0), (0.8, 7.0), (0.6, 20.0), (0.8, 7.0)])

    def scripted_evaluation(self):  # what SB3's evaluation leaves behind, from the script
        rate, reward = next(script)
        self.evaluations_timesteps.append(len(self.evaluations_timesteps) + 1)
        self.evaluations_results.append([reward] * 10)
        self.evaluations_length.append([1] * 10)
        self.evaluations_successes.append([1.0] * int(rate * 10) + [0.0] * (10 - int(rate * 10)))
        self.last_mean_reward = reward
        os.makedirs(os.path.dirname(self.log_path), exist_ok=True)  # SB3's _init_callback does
        np.savez(self.log_path, timesteps=self.evaluations_timesteps,
                 results=self.evaluations_results, ep_lengths=self.evaluations_length,
                 successes=self.evaluations_successes)
        return True

    monkeypatch.setattr(EvalCallback, "_on_step", scripted_evaluation)
    saved = []

    def make():
        made = RunEvalCallback(tmp_path, gym.make("FindPath2Point-v0"),
                              save_best=lambda model: saved.append(len(callback.evaluations_timesteps)))
        made.model = None  # set by SB3's init_callback; only handed to save_best here
        return made

    callback = make()
    for _ in range(4):
        callback._on_step()
    assert saved == [1, 2, 3]  # 0.5; 0.8 at 5; 0.8 at 7 -- not the 0.6 at reward 20
    with np.load(tmp_path / "evaluations.npz") as log:
        assert log["timesteps"].tolist() == [1, 2, 3, 4]
    callback = make()  # resume: the log's best (0.8 at 7) is the bar
    assert callback.best_key == (0.8, 7.0)
    callback._on_step()  # an equal evaluation is not a new best
    assert saved == [1, 2, 3]


def test_updates_per_transition_counts_gradient_steps_per_collected_transition():
    from agents.training.sb3_kwargs import updates_per_transition

    # PPO: 10 epochs of ceil(2048 / 512) = 4 minibatches per 32 x 64 decisions
    ppo = {"n_steps": 64, "batch_size": 512, "n_epochs": 10}
    assert updates_per_transition("ppo", ppo, 32) == 10 * 4 / 2048
    assert updates_per_transition("ppo", {**ppo, "batch_size": 500}, 32) == 10 * 5 / 2048
    # off-policy: gradient steps per (train_freq x n_envs) transitions; -1 is one per transition
    assert updates_per_transition("sac", {"train_freq": 8, "gradient_steps": 4}, 4) == 4 / 32
    assert updates_per_transition("td3", {"train_freq": 1, "gradient_steps": 1}, 1) == 1
    assert updates_per_transition("sac", {"train_freq": 4, "gradient_steps": -1}, 2) == 1
    assert updates_per_transition("sac", {"train_freq": [2, "step"], "gradient_steps": 1}, 1) == 0.5
    assert updates_per_transition("sac", {"train_freq": [1, "episode"]}, 1) is None
    assert updates_per_transition("sac", {}, 1) == 1  # SB3's defaults: train_freq 1, gradient_steps 1


def test_benchmark_report_writes_updates_per_transition_as_a_fraction_when_it_is_one():
    from agents.sweeps.benchmark.tables import updates_cell

    assert updates_cell(4 / 32) == "1/8" and updates_cell(1.0) == "1" and updates_cell(None) == "–"
    assert updates_cell(10 * 4 / 2048) == "0.0195"
