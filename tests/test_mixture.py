"""Mixtures of tiers (``configs/scenarios/*_random-mix.yaml``): one MDP, each component drawn as
it would be alone, bad files named, and a policy trained on one scored on each tier
(``findpath benchmark --score-tiers``)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

from agents.cli import main
from findpath_env.random_scenarios import (
    MDP_FIELDS, MixtureScenario, RandomScenario, load_random_scenario, tiers,
)
from findpath_env.scenario import ScenarioError, config_dir


@pytest.mark.parametrize("system", ["point", "arm"])
def test_every_tier_of_an_env_is_one_mdp(system):
    """Tiers differ in their distributions only: the same decision interval, bound, final time,
    RK4 step, arrival tolerance and safety geometry, so one policy can act on all of them."""
    bases = [load_random_scenario(system, t).base for t in tiers(system)]
    for key in MDP_FIELDS:
        values = [getattr(b, key) for b in bases]
        values = [dict(v) if key == "safety" else v for v in values]
        assert all(v == values[0] for v in values), (key, values)


@pytest.mark.parametrize("system", ["point", "arm"])
def test_mixture_draws_each_component_as_alone(system):
    mix = load_random_scenario(system, "random-mix")
    assert isinstance(mix, MixtureScenario) and mix.system == system
    assert [c.name for c in mix.components] == [f"{system}_random", f"{system}_random-hard"]
    assert np.allclose(mix.weights, [0.5, 0.5])
    rngs = [np.random.default_rng(s) for s in range(40)]
    params, states = mix.sample_each(rngs)
    for k in (0, 7, 39):  # row k is sample(rng_k, 1): one pick, then the component's own draws
        rng = np.random.default_rng(k)
        which = int(rng.random() >= 0.5)
        p, s = mix.components[which].sample(rng, 1)
        assert np.array_equal(p[0], params[k]) and np.array_equal(s[0], states[k])
    assert mix.admissible(states, params).all()
    # both components are drawn, each inside its own boxes
    low = np.stack([c.param_low for c in mix.components])
    high = np.stack([c.param_high for c in mix.components])
    inside = [(params >= lo - 1e-12).all(1) & (params <= hi + 1e-12).all(1) for lo, hi in zip(low, high)]
    assert inside[0].any() and inside[1].any() and (inside[0] | inside[1]).all()


def test_hidden_parameters_refuse_the_observation_expert_not_the_env_expert():
    """The point tiers' avoidance radii differ (6, 16) and are not observed: decoding an
    observation with one parameter vector would be wrong half the time, so it is refused; the
    env's own expert, which reads the episode's parameters, runs."""
    assert load_random_scenario("point", "random-mix").hidden_parameters == ("rap1", "rap2")
    assert load_random_scenario("arm", "random-mix").hidden_parameters == ()
    env = gym.make("findpath_env:FindPath2Point-v0", scenario="random-mix")
    with pytest.raises(ValueError, match="rap1, rap2 differ and are not in the observation"):
        env.unwrapped.base_params
    residual = gym.make("findpath_env:FindPath2Point-v0", scenario="random-mix",
                        expert_in_the_loop=True, residual_scale=0.3)
    check_env(residual.unwrapped, skip_render_check=True)
    raps, rap1 = set(), residual.unwrapped.system.param_names.index("rap1")
    for seed in range(12):
        residual.reset(seed=seed)
        raps.add(float(residual.unwrapped.params[rap1]))
        _, reward, *_ = residual.step(np.zeros(4, dtype=np.float32))
        assert np.isfinite(reward)
    assert raps == {6.0, 16.0}
    # the native vector env resets each row from its own component
    venv = gym.make_vec("findpath_env:FindPath2Point-v0", num_envs=8,
                        vectorization_mode="vector_entry_point", scenario="random-mix",
                        expert_in_the_loop=True, residual_scale=0.3)
    obs, _ = venv.reset(seed=3)
    single = [gym.make("findpath_env:FindPath2Point-v0", scenario="random-mix",
                       expert_in_the_loop=True, residual_scale=0.3).reset(seed=3 + i)[0]
              for i in range(8)]
    assert np.array_equal(obs, np.stack(single))


def _write(tmp_path, data, name="mix.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_bad_mixtures_name_the_field(tmp_path):
    fast = yaml.safe_load((config_dir() / "scenarios" / "point_random.yaml").read_text())
    fast.update(name="fast", frame_skip=10)
    _write(tmp_path, fast, "fast.yaml")
    cases = [
        ({"mixture": [{"tier": "random"}]}, "at least 2 components"),
        ({"mixture": [{"tier": "random"}, {"tier": "nowhere"}]}, "unknown tier 'nowhere'"),
        ({"mixture": [{"tier": "random"}, {"tier": "random", "weight": 0}]}, "mixture[1].weight"),
        ({"mixture": [{"tier": "random"}, {"tier": "random", "share": 1}]}, "unknown key"),
        ({"mixture": [{"tier": "random"}, {"tier": "fast.yaml"}]},
         "mixture[1] (fast) has frame_skip = 10 but mixture[0] (point_random) has 5"),
        ({"mixture": [{"tier": "random"}, {"tier": "random"}], "extra": 1}, "unknown key"),
    ]
    for extra, message in cases:
        path = _write(tmp_path, {"name": "m", "system": "point", **extra})
        with pytest.raises(ScenarioError, match=None) as info:
            load_random_scenario(path)
        assert message in str(info.value), (message, str(info.value))
    ok = _write(tmp_path, {"name": "m", "system": "point",
                           "mixture": [{"tier": "random", "weight": 3}, {"tier": "random-hard"}]})
    mix = load_random_scenario(ok)
    assert np.allclose(mix.weights, [0.75, 0.25]) and isinstance(mix.components[0], RandomScenario)


def test_benchmark_scores_a_mixture_run_on_each_tier(tmp_path, capsys):
    """``--tiers random-mix --score-tiers random,random-hard``: the expert's rows on each scored
    tier, the policy's rows on each with ``trained_on``, separate held-out caches per tier, and
    the committed model reproduces each row's own metrics under ``findpath eval --scenario``."""
    runs, out = tmp_path / "runs", tmp_path / "results"
    assert main(["benchmark", "--local", "--algos", "residual-ppo", "--envs", "FindPath2Point-v0",
                 "--tiers", "random-mix", "--score-tiers", "random,random-hard", "--seeds", "1",
                 "--timesteps", "128", "--eval-freq", "64", "--callback-episodes", "1",
                 "--save-freq", "64", "--eval-episodes", "4", "--no-progress-bar",
                 "--out", str(out), "--runs-dir", str(runs)]) == 0
    report = json.loads((out / "benchmark.json").read_text())
    rows = [(r["policy"], r["tier"], r.get("trained_on")) for r in report["rows"]]
    assert rows == [("expert", "random", None), ("expert-zoh", "random", None),
                    ("expert", "random-hard", None), ("expert-zoh", "random-hard", None),
                    ("residual-ppo", "random", "random-mix"),
                    ("residual-ppo", "random-hard", "random-mix")]
    run = runs / "residual-ppo" / "FindPath2Point-v0" / "random-mix" / "seed0"
    assert (run / "heldout_4_2000000_on-random.npz").exists()
    assert (run / "heldout_4_2000000_on-random-hard.npz").exists()
    assert report["budget"]["score_tiers"] == ["random", "random-hard"]
    text = (out / "benchmark.md").read_text()
    assert "| random-hard (trained on random-mix) |" in text and "every run scored on random" in text
    for row in report["rows"][4:]:
        capsys.readouterr()
        assert main(["eval", "--policy", row["model"], "--scenario", row["tier"], "--episodes", "4",
                     "--seed", str(report["budget"]["heldout_seed"]), "--json"]) == 0
        again = json.loads(capsys.readouterr().out)
        for key, value in row["model_metrics"].items():
            assert again[key] == value, (row["tier"], key)
    aggregate = json.loads((out / "aggregate.json").read_text())
    assert "residual-ppo[random-mix]" in json.dumps(aggregate)
