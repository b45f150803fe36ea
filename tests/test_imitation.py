"""findpath demos (Minari datasets), BC, DAgger and BC + PPO at smoke size."""

import json
from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy

from agents.cli import main
from agents.demos import load_dataset, make_demos, transitions
from agents.expert import LiapunovExpert
from agents.model_io import normalize_obs, read_meta

ENV = "FindPath2Point-v0"
#: the repo's bc.yml (the installed configs may be another checkout's)
BC_YML = str(Path(__file__).resolve().parents[1] / "configs" / "hyperparams" / "bc.yml")
#: BC / DAgger / PPO settings that take about a second
SMOKE = ["n_epochs=3", "n_envs=2", "batch_size=128", "ppo.n_steps=64", "ppo.batch_size=64",
         "ppo.n_epochs=1"]


@pytest.fixture(scope="module")
def demos(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("demos") / "point-expert-v0"
    make_demos(ENV, None, 2, out, seed=0, progress=False)
    return out


def train(out: Path, algo: str, *extra: str, demos: Path | None = None, flags=()) -> int:
    argv = ["train", "--algo", algo, "--env", ENV, "--out", str(out), "--no-progress-bar",
            "--conf-file", BC_YML, *flags]
    if demos is not None:
        argv += ["--demos", str(demos)]
    return main([*argv, "--hyperparams", *SMOKE, *extra])


# ---------------------------------------------------------------------- demos
def test_demos_writes_a_minari_dataset_of_expert_episodes(tmp_path, monkeypatch, capsys):
    out = tmp_path / "pts-v0"
    assert main(["demos", "--env", ENV, "--episodes", "2", "--seed", "5", "--out", str(out),
                 "--no-progress-bar"]) == 0
    assert "2 expert episodes" in capsys.readouterr().out
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    dataset = minari.load_dataset("pts-v0")
    assert dataset.total_episodes == 2 and dataset.spec.env_spec.id == ENV
    seeds = [m["seed"] for m in dataset.storage.get_episode_metadata([0, 1])]
    assert seeds == [5, 6]
    env = gym.make(ENV)
    expert = LiapunovExpert(env)
    steps = 0
    for episode in dataset.iterate_episodes():
        t = len(episode.actions)
        steps += t
        assert episode.observations.shape == (t + 1, 14) and episode.actions.shape == (t, 4)
        assert episode.rewards.shape == episode.terminations.shape == episode.truncations.shape == (t,)
        assert episode.terminations[-1] or episode.truncations[-1]
        assert not (episode.terminations[:-1].any() or episode.truncations[:-1].any())
        for key in ("is_success", "time", "liapunov", "arrival_time/object_0", "clearance/collision"):
            assert episode.infos[key].shape == (t + 1,), key
        assert episode.infos["is_success"][-1] == episode.terminations[-1]  # the expert succeeds
        # the actions are the expert's on the recorded states
        np.testing.assert_array_equal(episode.actions, expert.actions(episode.observations[:-1]))
        # the first observation is the reset of the recorded seed
        first, _ = env.reset(seed=int(seeds[episode.id]))
        np.testing.assert_array_equal(episode.observations[0], first)
    assert steps == dataset.total_steps
    obs, act = transitions(dataset)
    assert obs.shape == (steps, 14) and act.shape == (steps, 4)


def test_demos_same_seed_same_data(tmp_path, demos):
    again = make_demos(ENV, None, 2, tmp_path / "again", seed=0, progress=False)
    other = make_demos(ENV, None, 2, tmp_path / "other", seed=1, progress=False)
    a, b, c = (transitions(load_dataset(p)) for p in (demos, again, other))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert a[0].shape != c[0].shape or not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("case", ["zero_episodes", "file", "non_empty_dir", "dataset"])
def test_demos_bad_output_is_one_line_and_leaves_nothing(tmp_path, demos, capsys, case):
    out = tmp_path / "out"
    episodes = "1"
    if case == "zero_episodes":
        episodes = "0"
    elif case == "file":
        out.write_text("keep me")
    elif case == "non_empty_dir":
        out.mkdir()
        (out / "notes.txt").write_text("keep me")
    else:
        out = demos
    before = sorted(p.name for p in out.parent.iterdir())
    capsys.readouterr()
    assert main(["demos", "--env", ENV, "--episodes", episodes, "--out", str(out),
                 "--no-progress-bar"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and ("--episodes" in err or "--out" in err), err
    assert sorted(p.name for p in out.parent.iterdir()) == before  # nothing written, no temp dir
    if case == "file":
        assert out.read_text() == "keep me"


def test_demos_failed_write_leaves_no_partial_files(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(minari, "create_dataset_from_buffers", broken)
    with pytest.raises(OSError, match="disk full"):
        make_demos(ENV, None, 1, tmp_path / "sets" / "x-v0", progress=False)
    assert list((tmp_path / "sets").iterdir()) == []


# ---------------------------------------------------------------------- BC
def test_bc_reduces_the_loss_and_its_policy_loads_with_sb3_and_acts(tmp_path, demos):
    out = tmp_path / "bc"
    assert train(out, "bc", demos=demos) == 0
    log = json.loads((out / "imitation_log.json").read_text())
    losses = log["bc_losses"]
    assert len(losses) == 3 and losses[-1] < losses[0]
    assert log["demo_samples"] == load_dataset(demos).total_steps
    meta = read_meta(out / "final_model.zip")
    assert meta["algo"] == "ppo" and meta["imitation"] == "bc" and meta["obs_normalization"]
    model = PPO.load(out / "final_model.zip", device="cpu")
    assert isinstance(model.policy, ActorCriticPolicy)
    # it imitates: on the demonstrations its mean action is closer to the expert's than an
    # untrained policy's of the same architecture
    obs, act = transitions(load_dataset(demos))
    norm = normalize_obs(obs, meta["obs_normalization"])
    fresh = PPO("MlpPolicy", model.env or gym.make(ENV), policy_kwargs=model.policy_kwargs, seed=0)
    # nll: log_std started at the expert actions' spread (ppo.yml's -1 is far above it)
    np.testing.assert_allclose(model.policy.log_std.detach().numpy(), np.log(act.std(0)), atol=0.1)
    err = {name: float(np.mean((m.predict(norm, deterministic=True)[0] - act) ** 2))
           for name, m in (("bc", model), ("fresh", fresh))}
    assert err["bc"] < err["fresh"], err
    env = gym.make(ENV)
    o, _ = env.reset(seed=0)
    for _ in range(20):
        a, _ = model.predict(normalize_obs(o[None], meta["obs_normalization"]), deterministic=True)
        assert env.action_space.contains(a[0])
        o, *_ = env.step(a[0])
    capture = main(["eval", "--policy", str(out / "final_model.zip"), "--env", ENV,
                    "--episodes", "1", "--json"])
    assert capture == 0


def test_bc_same_seed_same_policy(tmp_path, demos):
    params = []
    for name in ("a", "b"):
        assert train(tmp_path / name, "bc", "n_epochs=1", demos=demos) == 0
        params.append(PPO.load(tmp_path / name / "final_model.zip", device="cpu").policy.state_dict())
    assert all(th.equal(params[0][k], params[1][k]) for k in params[0])


@pytest.mark.parametrize("relative", [False, True])
def test_bc_without_demos_collects_them_and_says_how_to_make_them(tmp_path, capsys, monkeypatch,
                                                                  relative):
    out = tmp_path / "bc"
    if relative:  # `findpath train --out runs/bc`: Minari must get an absolute dataset root
        monkeypatch.chdir(tmp_path)
        out = Path("bc")
    assert train(out, "bc", "demo_episodes=1", "n_epochs=1") == 0
    printed = capsys.readouterr().out
    assert "findpath demos" in printed
    dataset = load_dataset(out / "demos")
    assert dataset.total_episodes == 1
    assert json.loads((out / "imitation_log.json").read_text())["demo_samples"] == dataset.total_steps


@pytest.mark.parametrize("extra, demos_path, words", [
    ((), "missing", ["--demos", "findpath demos"]),
    (("loss=huber",), None, ["loss", "nll"]),
    (("dagger_beta=2",), None, ["dagger_beta", "[0, 1]"]),
    (("dagger_select=mean",), None, ["dagger_select", "best"]),
    (("n_epocs=3",), None, ["unknown", "n_epocs"]),
    (("ppo.n_steps=0",), None, ["n_steps", "positive integer"]),
])
def test_bad_imitation_input_is_one_line(tmp_path, demos, capsys, extra, demos_path, words):
    path = tmp_path / demos_path if demos_path else demos
    assert train(tmp_path / "run", "bc", *extra, demos=path) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert not (tmp_path / "run").exists()


def test_demos_of_another_env_are_refused(tmp_path, demos, capsys):
    argv = ["train", "--algo", "bc", "--env", "FindPath2Arm-v0", "--demos", str(demos),
            "--out", str(tmp_path / "run"), "--no-progress-bar", "--conf-file", BC_YML]
    assert main(argv) == 2
    assert "FindPath2Point-v0" in capsys.readouterr().err


# ---------------------------------------------------------------------- DAgger
def test_dagger_aggregates_more_expert_labelled_data_each_round(tmp_path, demos):
    out = tmp_path / "dagger"
    assert train(out, "dagger", "dagger_rounds=2", "dagger_episodes=1", "n_epochs=1",
                 demos=demos) == 0
    log = json.loads((out / "imitation_log.json").read_text())
    rounds = log["rounds"]
    assert [r["round"] for r in rounds] == [0, 1]
    assert [r["beta"] for r in rounds] == [0.5, 0.0]  # expert mixed in in round 0 only
    samples = [log["demo_samples"]] + [r["samples"] for r in rounds]
    assert all(b - a == r["new_samples"] > 0 for a, b, r in zip(samples, samples[1:], rounds))
    assert 0 < rounds[0]["expert_share"] < 1 and rounds[1]["expert_share"] == 0
    assert read_meta(out / "final_model.zip")["imitation"] == "dagger"
    PPO.load(out / "final_model.zip", device="cpu")


def test_dagger_keeps_the_policy_that_did_best_on_its_learner_only_rollouts(tmp_path, demos,
                                                                          monkeypatch):
    """Scripted rollout success rates: round 0 (expert mixed in: not a measure of the learner)
    0.9, round 1 (the policy fitted after round 0) 1.0, round 2 0.2, the final check 0.0. The
    policy kept is round 1's, which is what a one-round run ending there ('last') saves."""
    import agents.imitation as imitation

    real = imitation.dagger_rollout
    scripted = iter([0.9, 1.0, 0.2, 0.0])

    def rollout(*args, **kwargs):
        states, labels, stats = real(*args, **kwargs)
        return states, labels, {**stats, "success_rate": next(scripted)}

    monkeypatch.setattr(imitation, "dagger_rollout", rollout)
    common = ("dagger_episodes=1", "n_epochs=1")
    assert train(tmp_path / "best", "dagger", "dagger_rounds=3", *common, demos=demos) == 0
    log = json.loads((tmp_path / "best" / "imitation_log.json").read_text())
    assert log["selected"] == {"policy_of_round": 1, "success_rate": 1.0}
    assert log["final_check"]["success_rate"] == 0.0 and len(log["rounds"]) == 3
    monkeypatch.setattr(imitation, "dagger_rollout", real)
    assert train(tmp_path / "one", "dagger", "dagger_rounds=1", "dagger_select=last", *common,
                 demos=demos) == 0
    assert "selected" not in json.loads((tmp_path / "one" / "imitation_log.json").read_text())
    kept, one = (PPO.load(tmp_path / d / "final_model.zip", device="cpu").policy.state_dict()
                 for d in ("best", "one"))
    assert all(th.equal(kept[k], one[k]) for k in kept)


def test_dagger_rollout_labels_every_visited_state_with_the_expert():
    from agents.imitation import dagger_rollout
    from agents.vec_adapter import make_vector

    venv = make_vector(ENV, 2)
    expert = LiapunovExpert(venv)
    zero = lambda obs: np.zeros((len(obs), 4), dtype=np.float32)  # noqa: E731
    states, labels, stats = dagger_rollout(venv, zero, expert.actions, 1.0, 1, seed=0)
    np.testing.assert_array_equal(labels, expert.actions(states))
    assert stats["expert_share"] == 1.0 and stats["success_rate"] == 1.0  # the expert acted
    states0, labels0, stats0 = dagger_rollout(venv, zero, expert.actions, 0.0, 1, seed=0)
    assert stats0["expert_share"] == 0.0
    np.testing.assert_array_equal(labels0, expert.actions(states0))
    # the zero policy does not follow the expert's path
    assert states0.shape != states.shape or not np.array_equal(states0, states)


# ---------------------------------------------------------------------- BC + PPO
def test_bc_ppo_continues_the_bc_policy_with_ppo(tmp_path, demos):
    out = tmp_path / "bc_ppo"
    assert train(out, "bc-ppo", "ppo.critic_warmup=1000", "warm_start_log_std=-3.0", demos=demos,
                 flags=["-n", "128", "--n-envs", "2", "--eval-freq", "64",
                        "--eval-episodes", "1"]) == 0
    meta = read_meta(out / "final_model.zip")
    assert meta["algo"] == "ppo" and meta["warm_start"]["model"] == str(out / "bc" / "final_model.zip")
    model = PPO.load(out / "final_model.zip", device="cpu")
    assert model.num_timesteps >= 128
    # critic warm-up over the whole run: the actor is BC's but for the last update
    bc = PPO.load(out / "bc" / "final_model.zip", device="cpu").policy.mlp_extractor.policy_net
    for a, b in zip(model.policy.mlp_extractor.policy_net.parameters(), bc.parameters()):
        assert th.max(th.abs(a - b)) < 0.01
    assert th.max(th.abs(model.policy.log_std + 3.0)) < 0.01  # ppo.yml's log_std_init is -1
    assert (out / "bc" / "imitation_log.json").is_file() and (out / "config.yml").is_file()
    # PPO's rollouts did not move BC's observation statistics: the policy was fitted on them
    bc_stats = read_meta(out / "bc" / "final_model.zip")["obs_normalization"]
    stats = meta["obs_normalization"]
    for key in ("mean", "var", "count"):
        np.testing.assert_array_equal(stats[key], bc_stats[key])


def test_warm_start_copies_the_bc_policy_and_its_statistics(tmp_path, demos):
    from agents.training.warm_start import warm_start

    out = tmp_path / "bc"
    assert train(out, "bc", "n_epochs=1", demos=demos) == 0
    bc = PPO.load(out / "final_model.zip", device="cpu")
    stats = read_meta(out / "final_model.zip")["obs_normalization"]
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    env = VecNormalize(DummyVecEnv([lambda: gym.make(ENV)]))
    model = PPO("MlpPolicy", env, policy_kwargs=bc.policy_kwargs, seed=1)
    warm_start(model, env, {"model": str(out / "final_model.zip"), "log_std": -3.0})
    for (name, a), b in zip(model.policy.state_dict().items(), bc.policy.state_dict().values()):
        if name != "log_std":
            assert th.equal(a, b), name
    assert th.all(model.policy.log_std == -3.0)
    np.testing.assert_array_equal(env.obs_rms.mean, stats["mean"])


def test_timesteps_are_refused_for_bc(tmp_path, demos, capsys):
    assert train(tmp_path / "run", "bc", demos=demos, flags=["-n", "1000"]) == 2
    assert "--timesteps" in capsys.readouterr().err and not (tmp_path / "run").exists()


def test_a_bc_file_lacking_keys_is_refused(tmp_path, demos, capsys):
    conf = tmp_path / "bc.yml"
    conf.write_text(f"{ENV}:\n  loss: mse\n")
    assert train(tmp_path / "run", "bc", demos=demos, flags=["--conf-file", str(conf)]) == 2
    err = capsys.readouterr().err
    assert "lacks" in err and "learning_rate" in err and "loss" not in err.split("lacks")[1]
