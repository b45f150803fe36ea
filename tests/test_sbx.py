"""SBX (SB3's algorithms on JAX, the ``sbx`` extra) as a findpath learner: the same CLI,
hyperparameter files, checkpoints, resume, evaluation and benchmark; its models load from data
only (a crafted pickle inside one never runs); without the extra, one line says what to install.
"""

from __future__ import annotations

import importlib.util
import json
import sys

import numpy as np
import pytest
import yaml

from agents.cli import main
from conftest import one_line_error, poisoned_data, rewrite_zip

POINT = "FindPath2Point-v0"
needs_sbx = pytest.mark.skipif(importlib.util.find_spec("sbx") is None,
                               reason="the 'sbx' extra is not installed")
#: off-policy SBX at smoke size (seconds), with small networks
SMOKE = ["learning_starts=32", "batch_size=32", "policy_kwargs=dict(net_arch=[16, 16])"]
EVAL = ["--episodes", "3", "--seed", "5", "--json", "--no-progress-bar"]


def train_argv(algo: str, out, *extra: str) -> list[str]:
    return ["train", "--algo", algo, "--env", POINT, "-n", "200", "--n-envs", "2",
            "--eval-freq", "100", "--eval-episodes", "1", "--save-freq", "100", "--out", str(out),
            "--no-progress-bar", *extra]


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    """``findpath train --algo sbx-sac`` at smoke size: its run folder."""
    out = tmp_path_factory.mktemp("sbx") / "run"
    assert main(train_argv("sbx-sac", out, "--hyperparams", *SMOKE)) == 0
    return out


def eval_json(capsys, *argv) -> dict:
    capsys.readouterr()
    assert main(["eval", *argv, *EVAL]) == 0
    return json.loads(capsys.readouterr().out)


# ---------------------------------------------------------------------- the missing extra
def test_without_the_sbx_extra_one_line_says_what_to_install(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "sbx", None)  # `import sbx` now fails
    one_line_error(capsys, ["train", "--algo", "sbx-ppo", "--env", POINT],
                   "--algo sbx-ppo needs the 'sbx' extra (sbx is missing)",
                   "pip install 'findpath[sbx]'")


# ---------------------------------------------------------------------- hyperparameters
def test_sbx_reads_its_sb3_twins_hyperparameter_file():
    from agents.training.hyperparams import hyperparams_path, resolve_config

    assert hyperparams_path("sbx-sac").name == "sac.yml"
    assert hyperparams_path("sbx-ppo").name == "ppo.yml"
    assert hyperparams_path("sbx-crossq").name == "sbx-crossq.yml"
    assert resolve_config("sbx-td3", POINT, False, None, {}) == \
        resolve_config("td3", POINT, False, None, {})


@needs_sbx
@pytest.mark.parametrize("algo", ["sbx-sac", "sbx-td3", "sbx-crossq", "sbx-ppo"])
def test_every_packaged_block_builds_the_sbx_algorithm(algo):
    """Each env's block of the file an SBX algorithm reads is accepted by its constructor
    (zoo's policy_kwargs strings, action noise, schedules)."""
    from agents.training.hyperparams import resolve_config
    from agents.training.sb3_kwargs import algo_kwargs

    for env in ("FindPath2Point-v0", "FindPath2Arm-v0"):
        kwargs = algo_kwargs(algo, resolve_config(algo, env, False, None, {}), 4)
        assert kwargs["policy"] == "MlpPolicy" and "net_arch" in kwargs["policy_kwargs"]


@needs_sbx
def test_torch_activation_names_become_jax_functions(capsys):
    import jax

    from agents.training.sb3_kwargs import algo_kwargs

    kwargs = algo_kwargs("sbx-ppo", {"policy_kwargs": "dict(activation_fn=nn.LeakyReLU)"}, 4)
    assert kwargs["policy_kwargs"]["activation_fn"] is jax.nn.leaky_relu
    one_line_error(capsys, ["train", "--algo", "sbx-ppo", "--env", POINT, "--hyperparams",
                            "policy_kwargs=dict(optimizer_class=th.optim.SGD)"],
                   "optimizer_class", "optax")


@needs_sbx
def test_residual_learning_is_refused_for_sbx(capsys, tmp_path):
    one_line_error(capsys, ["train", "--algo", "sbx-sac", "--env", POINT, "--residual", "--out",
                            str(tmp_path / "r")], "--residual", "sbx-sac")


# ---------------------------------------------------------------------- the model file
def _perturbed(model):
    """``model`` with every array of its flax states and its PRNG key moved off their initial
    values (a fresh model of the same seed has the initial ones)."""
    import jax
    import jax.numpy as jnp
    from flax import serialization

    from agents.sbx_state import _states

    for part, states in _states(model).items():
        owner = model if part == "model" else model.policy
        for i, (name, value) in enumerate(states.items()):
            moved = jax.tree_util.tree_map(
                lambda x, i=i: np.asarray(x) + np.asarray(i + 2, dtype=np.asarray(x).dtype),
                serialization.to_state_dict(value))
            setattr(owner, name, jax.tree_util.tree_map(
                jnp.asarray, serialization.from_state_dict(value, moved)))
    return model


@needs_sbx
@pytest.mark.parametrize("algo", ["sbx-sac", "sbx-td3", "sbx-crossq", "sbx-ppo"])
def test_model_round_trip_restores_every_state(algo, tmp_path):
    """save_model then load_model gives back every parameter, target parameter, batch statistic,
    optimiser state and PRNG key bit for bit, and the same actions."""
    import jax

    from agents.model_io import algo_class, load_model, save_model
    from agents.run_config import RunConfig
    from agents.sbx_state import _states
    from agents.training.hyperparams import resolve_config
    from agents.training.sb3_env import make_sb3_env
    from agents.training.sb3_kwargs import algo_kwargs

    block = {**resolve_config(algo, POINT, False, None, {}), "normalize": False,
             "policy_kwargs": "dict(net_arch=[8, 8])"}
    config = RunConfig(algo=algo, env=POINT, scenario=None, seed=3, residual=False, n_envs=2,
                       n_timesteps=64, eval_freq=64, eval_episodes=1, save_freq=64, device="cpu",
                       hyperparams=block, command="test")
    env = make_sb3_env(config, 2, 3)
    model = _perturbed(algo_class(algo)(env=env, seed=3, verbose=0, **algo_kwargs(algo, block, 4)))
    path = tmp_path / "model.zip"
    save_model(model, path, {"algo": algo, "env": POINT, "env_options": {}})
    loaded, meta = load_model(path)
    assert meta["algo"] == algo
    before, after = _states(model), _states(loaded)
    assert {p: sorted(s) for p, s in before.items()} == {p: sorted(s) for p, s in after.items()}
    for part in before:
        for name in before[part]:
            a, b = (jax.tree_util.tree_leaves(x[part][name]) for x in (before, after))
            assert len(a) == len(b) > 0
            assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b)), name
    obs = np.random.default_rng(0).normal(size=(5, env.observation_space.shape[0]))
    assert np.array_equal(model.predict(obs.astype(np.float32), deterministic=True)[0],
                          loaded.predict(obs.astype(np.float32), deterministic=True)[0])
    env.close()


@needs_sbx
def test_train_checkpoints_resume_and_eval(sac_run, capsys):
    """The run folder of SB3 training (checkpoint pointer, replay buffer and VecNormalize as
    .npz, EvalCallback log and best model); --resume continues the step count; findpath eval
    reads the model from its findpath.json."""
    from agents.model_io import load_model, read_meta

    pointer = json.loads((sac_run / "checkpoint.json").read_text())
    assert pointer["replay_buffer"].endswith(".npz") and pointer["vecnormalize"].endswith(".npz")
    with np.load(sac_run / "evaluations.npz") as log:
        assert len(log["timesteps"]) >= 2 and "successes" in log
    assert read_meta(sac_run / "best_model.zip")["algo"] == "sbx-sac"
    first = eval_json(capsys, "--policy", str(sac_run / "final_model.zip"))
    assert first["episodes"] == 3 and first["env"] == POINT
    assert eval_json(capsys, "--policy", str(sac_run / "final_model.zip")) == first
    assert main(["train", "--resume", "--out", str(sac_run), "-n", "300", "--no-progress-bar"]) == 0
    model, meta = load_model(sac_run / "final_model.zip")
    assert model.num_timesteps == meta["num_timesteps"] >= 300
    assert json.loads((sac_run / "checkpoint.json").read_text())["timesteps"] > pointer["timesteps"]


@needs_sbx
def test_poisoned_sbx_zip_loads_from_data_without_running(sac_run, tmp_path, capsys):
    """Every pickle of an SBX zip's data (its policy, flax states, PRNG key) replaced by a payload
    that writes a file: findpath's loading never runs it and evaluates the same; SBX's own
    loading runs it."""
    import sbx

    marker = tmp_path / "marker"
    model = sac_run / "best_model.zip"
    evil = tmp_path / "evil.zip"
    rewrite_zip(model, evil, lambda n, b: poisoned_data(b, marker) if n == "data" else b)
    clean = eval_json(capsys, "--policy", str(model))
    got = eval_json(capsys, "--policy", str(evil))
    assert not marker.exists()
    assert {k: v for k, v in got.items() if k != "policy"} == \
        {k: v for k, v in clean.items() if k != "policy"}
    with pytest.raises(Exception):  # noqa: B017 (whatever the garbage settings then break)
        sbx.SAC.load(evil)
    assert marker.read_text() == "ran"


@needs_sbx
def test_sbx_zip_without_its_state_as_data_is_refused(sac_run, tmp_path, capsys):
    """Without sbx_state.msgpack the parameters exist only as a pickle: refused in one line,
    nothing run; trusted, SBX's own loading reads it."""
    from agents.sbx_state import STATE_MEMBER

    marker = tmp_path / "marker"
    model = sac_run / "best_model.zip"
    bare, evil = tmp_path / "bare.zip", tmp_path / "evil.zip"
    rewrite_zip(model, bare, lambda n, b: None if n == STATE_MEMBER else b)
    rewrite_zip(bare, evil, lambda n, b: poisoned_data(b, marker) if n == "data" else b)
    for path in (bare, evil):
        one_line_error(capsys, ["eval", "--policy", str(path), *EVAL], STATE_MEMBER,
                       "--trust-pickle")
    assert not marker.exists()
    trusted = eval_json(capsys, "--policy", str(bare), "--trust-pickle")
    assert trusted == {**eval_json(capsys, "--policy", str(model)), "policy": str(bare)}


@needs_sbx
def test_crafted_state_member_is_refused(sac_run, tmp_path, capsys):
    """A state whose arrays do not fit the model (another shape) is refused, naming the array."""
    from flax import serialization

    from agents.sbx_state import STATE_MEMBER

    def shrink(name, data):
        if name != STATE_MEMBER:
            return data
        state = serialization.msgpack_restore(data)
        params = state["policy"]["actor_state"]["params"]
        layer = next(iter(params["params"].values()))
        layer["kernel"] = layer["kernel"][:-1]
        return serialization.msgpack_serialize(state)

    odd = tmp_path / "odd.zip"
    rewrite_zip(sac_run / "best_model.zip", odd, shrink)
    one_line_error(capsys, ["eval", "--policy", str(odd), *EVAL], "policy.actor_state",
                   "kernel", "has shape")


# ---------------------------------------------------------------------- the benchmark
@needs_sbx
def test_benchmark_runs_an_sbx_policy_and_eval_reproduces_its_row(tmp_path, capsys):
    """``findpath benchmark --local --algos sbx-ppo``: its row, its committed model, and
    ``findpath eval`` of that model on the held-out seeds gives the row's model_metrics."""
    from agents.sweeps.benchmark.heldout import HELDOUT_SEED
    from agents.training.hyperparams import resolve_config
    from findpath_env.scenario import load_scenario

    tier = tmp_path / "short.yaml"  # Example 1 stopped at t = 0.3: 10-step episodes
    tier.write_text(yaml.safe_dump({**load_scenario("example1").to_dict(), "t_final": 0.3}))
    conf = tmp_path / "sbx_ppo_smoke.yml"
    conf.write_text(yaml.safe_dump({POINT: {**resolve_config("sbx-ppo", POINT, False, None, {}),
                                            "n_envs": 2, "n_steps": 32, "batch_size": 32,
                                            "n_epochs": 1}}))
    out = tmp_path / "results"
    assert main(["benchmark", "--local", "--algos", "sbx-ppo", "--envs", POINT, "--tiers",
                 str(tier), "--seeds", "1", "--timesteps", "64", "--eval-episodes", "4",
                 "--eval-freq", "64", "--callback-episodes", "1", "--save-freq", "64",
                 "--conf-file", str(conf), "--out", str(out), "--runs-dir", str(tmp_path / "runs"),
                 "--no-progress-bar"]) == 0
    rows = json.loads((out / "benchmark.json").read_text())["rows"]
    row = next(r for r in rows if r["policy"] == "sbx-ppo")
    assert row["timesteps"] == 64 and row["seeds"] == [0]
    capsys.readouterr()
    assert main(["eval", "--policy", row["model"], "--scenario", str(tier), "--episodes", "4",
                 "--seed", str(HELDOUT_SEED), "--json", "--no-progress-bar"]) == 0
    got = json.loads(capsys.readouterr().out)
    for metric, value in row["model_metrics"].items():
        assert got[metric] == value, metric
