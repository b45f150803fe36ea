"""Bad input at every public entry point: a clear error naming what is wrong and what is allowed,
never a traceback from deep inside NumPy, nothing half-written.

Complements the field-by-field scenario checks of ``test_scenario.py``, the env checks of
``test_envs.py`` / ``test_vector_env.py`` / ``test_pettingzoo.py`` and the in-process CLI checks of
``test_cli_rl.py``: here the same errors are reached through files, ``gymnasium.make`` /
``make_vec`` keywords and the ``findpath`` command run as a user runs it (a fresh interpreter).
"""

from __future__ import annotations

import copy
import functools
import operator
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import findpath_env  # noqa: F401  (registers the envs)
from findpath_env.pettingzoo import two_arm_v0, two_point_v0
from findpath_env.random_scenarios import load_random_scenario
from findpath_env.scenario import ScenarioError, config_dir, load_scenario

POINT, ARM = "FindPath2Point-v0", "FindPath2Arm-v0"
REPO = Path(__file__).resolve().parents[1]


def raises_naming(exc_type, call, *fragments):
    """``call()`` raises ``exc_type`` whose message contains every fragment; returns the message."""
    with pytest.raises(exc_type) as info:
        call()
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    return message


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def edited(data: dict, path: tuple, value=None, delete: bool = False) -> dict:
    """A deep copy of ``data`` with ``path`` set to ``value`` (or deleted)."""
    data = copy.deepcopy(data)
    parent = functools.reduce(operator.getitem, path[:-1], data)
    if delete:
        parent.pop(path[-1])
    else:
        parent[path[-1]] = value
    return data


# =============================================================================== scenario files
def test_file_problems_through_the_env_constructor(tmp_path):
    """Missing, not a file, empty, not a mapping, malformed YAML, not UTF-8: each names the file
    and the problem, through ``gymnasium.make`` as through ``load_scenario``."""
    (tmp_path / "empty.yaml").write_text("")
    (tmp_path / "scalar.yaml").write_text("42\n")
    (tmp_path / "tabs.yaml").write_text("name: x\n\tsystem: point\n")
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00name: x")
    (tmp_path / "adir.yaml").mkdir()
    cases = [
        ("missing.yaml", ("missing.yaml", "does not exist or is not a file")),
        ("adir.yaml", ("adir.yaml", "does not exist or is not a file")),
        ("empty.yaml", ("empty.yaml", "must be a mapping", "NoneType")),
        ("scalar.yaml", ("scalar.yaml", "must be a mapping", "int")),
        ("tabs.yaml", ("tabs.yaml", "is not valid YAML", "line 2")),
        ("binary.yaml", ("binary.yaml", "cannot be read", "utf-8")),
    ]
    for name, fragments in cases:
        path = tmp_path / name
        raises_naming(ScenarioError, lambda: gym.make(POINT, scenario=str(path)), *fragments)
        raises_naming(ScenarioError, lambda: load_scenario(path), *fragments)


def test_unreadable_file(tmp_path, monkeypatch):
    path = write_yaml(tmp_path / "locked.yaml", load_scenario("example1").to_dict())
    if os.geteuid() != 0:  # root reads through chmod 000, so only a normal user can test it so
        path.chmod(0o000)
        try:
            raises_naming(ScenarioError, lambda: load_scenario(path), "locked.yaml", "cannot be read")
        finally:
            path.chmod(0o644)
    # as root (CI), the read itself is made to fail the way chmod 000 makes it fail
    real = Path.read_text

    def denied(self, *args, **kwargs):
        if self.name == "locked.yaml":
            raise PermissionError(13, "Permission denied", str(self))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", denied)
    raises_naming(ScenarioError, lambda: gym.make(POINT, scenario=str(path)),
                  "locked.yaml", "cannot be read", "Permission denied")


#: edits of a paper example written to a file and loaded by the env (fragments: wrong, allowed)
FILE_CASES = [
    ("example1", ("weather",), "rain", ("unknown key(s) ['weather']", "allowed:", "t_final")),
    ("example1", ("parameters",), [1, 2], ("parameters must be a mapping", "list")),
    ("example1", ("t_final",), "30s", ("t_final must be a number", "str")),
    ("example1", ("control_bound",), [150, 150, 0, 150], ("control_bound[2] must be > 0",)),
    ("example1", ("parameters", "rp2"), float("inf"), ("parameters.rp2 must be finite",)),
    ("example1", ("safety", "object_radius"), "big", ("safety.object_radius must be a number",)),
    ("example1", ("description",), 7, ("description must be a string",)),
    ("example1", ("paper",), [29.4], ("paper must be a mapping",)),
    ("example2", ("parameters", "p2"), [12.5, 0.0], ("targets overlap", "must be disjoint")),
    ("example3", ("parameters", "p2"), [0.0, 0.55], ("targets overlap", "must be disjoint")),
    # object 2 starts inside T1 (its antitarget)
    ("example1", ("initial_state",), [-25, 0, 0, 0, 12, 0, 0, 0],
     ("initial_state is outside the domain", "W1 (object 2 vs target T1)", "must be > 0")),
    # gripper 1 on T2's centre (0, -0.6), seen from its base (-1.5, 0)
    ("example3", ("initial_state",), [-0.3805, 0.0, 1.6155, 0.0, 0.785, 0.0, 1.8, 0.0],
     ("initial_state is outside the domain", "V1 (gripper 1 vs target T2)", "must be > 0")),
    ("example4", ("parameters", "min_extension"), 2.5, ("min_extension must be <",)),
]


@pytest.mark.parametrize("example, path, value, fragments", FILE_CASES,
                         ids=[f"{c[0]}-{c[1][-1]}-{i}" for i, c in enumerate(FILE_CASES)])
def test_bad_scenario_file_through_the_env(tmp_path, example, path, value, fragments):
    raw = yaml.safe_load((config_dir() / "paper" / f"{example}.yaml").read_text())
    file = write_yaml(tmp_path / "bad.yaml", edited(raw, path, value))
    env_id = POINT if load_scenario(example).system == "point" else ARM
    raises_naming(ScenarioError, lambda: gym.make(env_id, scenario=str(file)), *fragments)


# =============================================================================== random scenarios
def _random_raw():
    return yaml.safe_load((config_dir() / "scenarios" / "point_random.yaml").read_text())


RANDOM_CASES = [
    (("colour",), "red", ("unknown key(s) ['colour']", "allowed:", "max_tries")),
    (("base",), "example9", ("unknown scenario 'example9'", "valid names")),
    (("base",), "example3", ("base 'example3' is a 'arm' scenario", "'point'")),
    (("t_final",), -3, ("t_final must be > 0",)),
    (("sample",), [1], ("sample must be a mapping",)),
    (("sample", "velocity"), 1, ("unknown key(s) ['velocity'] in sample", "initial_state")),
    (("sample", "parameters", "rp1"), {"low": 1, "high": 2},
     ("unknown key(s) ['rp1'] in sample.parameters", "['p1', 'p2']")),
    (("sample", "initial_state", "low"), [30] * 8, ("low[0] = 30.0 must be <= high[0]",)),
    (("sample", "initial_state", "high"), [1] * 7, ("initial_state.high must be a list of 8 numbers",)),
    (("sample", "initial_state", "mid"), [0] * 8, ("unknown key(s) ['mid']", "['high', 'low']")),
    (("sample", "parameters", "p1", "low"), [float("nan"), 0], ("p1.low[0] must be finite",)),
    (("max_tries",), 0, ("max_tries must be an integer >= 1", "got 0")),
    (("max_tries",), 2.5, ("max_tries must be an integer >= 1", "2.5")),
    (("name",), "", ("name must be a non-empty string",)),
]


@pytest.mark.parametrize("path, value, fragments", RANDOM_CASES,
                         ids=[f"{c[0][-1]}-{i}" for i, c in enumerate(RANDOM_CASES)])
def test_bad_random_scenario_file(tmp_path, path, value, fragments):
    file = write_yaml(tmp_path / "dist.yaml", edited(_random_raw(), path, value))
    raises_naming(ScenarioError, lambda: load_random_scenario(file), *fragments)
    raises_naming(ScenarioError, lambda: gym.make(POINT, scenario=str(file)), *fragments)


@pytest.mark.parametrize("key, fragment", [
    ("base", "missing required key 'base'"),
    ("sample", "missing required key 'sample'"),
])
def test_half_a_distribution_is_reported_as_one(tmp_path, key, fragment):
    """A distribution file missing ``base`` or ``sample`` is not misread as a fixed scenario
    with unknown keys."""
    file = write_yaml(tmp_path / "dist.yaml", edited(_random_raw(), (key,), delete=True))
    message = raises_naming(ScenarioError, lambda: gym.make(POINT, scenario=str(file)), fragment)
    assert "unknown key" not in message


def test_impossible_distribution_fails_at_reset_with_advice(tmp_path):
    """Every sample has object 1 inside T2: rejection sampling gives up after ``max_tries``."""
    raw = edited(_random_raw(), ("sample", "initial_state"),
                 {"low": [-12, 0, 0, 0, 12, 0, 0, 0], "high": [-12, 0, 0, 0, 12, 0, 0, 0]})
    file = write_yaml(tmp_path / "dist.yaml", {**raw, "max_tries": 5})
    for env in (gym.make(POINT, scenario=str(file)), gym.make_vec(POINT, num_envs=2, scenario=str(file))):
        raises_naming(ScenarioError, lambda: env.reset(seed=0),
                      "no admissible sample in max_tries=5", "widen the sample boxes")


# =============================================================================== constructors
CONSTRUCTOR_CASES = [
    ({"scenario": "example9"}, ValueError, ("unknown scenario 'example9'", "example1", "'random'")),
    ({"scenario": "Random"}, ValueError, ("unknown scenario 'Random'", "'random'")),
    ({"scenario": 5}, ValueError, ("scenario must be a name, a path", "got int")),
    ({"scenario": "example3"}, ValueError, ("'arm' scenario", "needs a 'point' one")),
    ({"foo": 1}, TypeError, ("unknown keyword argument(s) ['foo']", "allowed:", "success_tolerance")),
    ({"reward": [1.0]}, ValueError, ("reward must be a dict or RewardConfig", "list")),
    ({"reward": {"bonus": 1}}, ValueError, ("unknown reward key(s) ['bonus']", "success_bonus")),
    ({"reward": {"gamma": 2}}, ValueError, ("reward.gamma must be in [0, 1]",)),
    ({"reward": {"gamma": "x"}}, ValueError, ("reward.gamma must be a finite number",)),
    ({"reward": {"liapunov_cap": 0}}, ValueError, ("liapunov_cap > 0",)),
    ({"reward": {"liapunov_scale": 0}}, ValueError, ("liapunov_scale > 0",)),
    ({"reward": {"success_bonus": float("nan")}}, ValueError, ("reward.success_bonus", "finite")),
    ({"success_tolerance": -1}, ValueError, ("success_tolerance must be a finite number >= 0",)),
    ({"success_tolerance": "big"}, ValueError, ("success_tolerance", "'big'")),
    ({"success_tolerance": float("nan")}, ValueError, ("success_tolerance", "nan")),
    ({"success_speed": float("inf")}, ValueError, ("success_speed must be a finite number", "inf")),
    ({"residual_scale": -0.5}, ValueError, ("residual_scale must be a finite number >= 0",)),
    ({"expert_in_the_loop": "no"}, ValueError, ("expert_in_the_loop must be True or False", "'no'")),
    ({"render_mode": "ascii"}, ValueError, ("render_mode must be one of", "rgb_array")),
]


@pytest.mark.filterwarnings("ignore:.*render_mode='ascii'")  # gymnasium.make's own warning
@pytest.mark.parametrize("kwargs, exc, fragments", CONSTRUCTOR_CASES,
                         ids=[str(sorted(c[0].items()))[:40] for c in CONSTRUCTOR_CASES])
def test_bad_constructor_arguments(kwargs, exc, fragments):
    raises_naming(exc, lambda: gym.make(POINT, **kwargs), *fragments)
    if "render_mode" not in kwargs:  # the vector env takes the same keywords (it does not render)
        raises_naming(exc, lambda: gym.make_vec(POINT, num_envs=2, **kwargs), *fragments)
    if "foo" not in kwargs:  # and so does PettingZoo (its own fixed signature)
        raises_naming(exc, lambda: two_point_v0.parallel_env(**kwargs), *fragments)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"local_ratio": float("nan")}, "local_ratio must be a number in [0, 1]"),
    ({"local_ratio": True}, "local_ratio must be a number in [0, 1]"),
    ({"max_cycles": 2.5}, "max_cycles must be a positive integer"),
    ({"arrived_agents": None}, "arrived_agents must be one of ['expert', 'zero', 'keep_acting']"),
])
def test_bad_pettingzoo_constructor_arguments(kwargs, fragment):
    raises_naming(ValueError, lambda: two_arm_v0.parallel_env(**kwargs), fragment)


@pytest.mark.parametrize("num_envs", [0, -1, 2.0, True])
def test_bad_num_envs(num_envs):
    raises_naming(ValueError, lambda: gym.make_vec(ARM, num_envs=num_envs),
                  "num_envs must be an integer >= 1")


# =============================================================================== reset / step
STEP_CASES = [
    (np.array([0.0, np.nan, 0.0, 0.0]), ("action must be finite",)),
    (np.array([np.inf, 0.0, 0.0, 0.0]), ("action must be finite", "inf")),
    ([-np.inf, 0, 0, 0], ("action must be finite",)),
    (np.zeros(5), ("action must have shape (4,)", "(5,)")),
    (np.zeros((1, 4)), ("action must have shape (4,)", "(1, 4)")),
    (0.5, ("action must have shape (4,)", "()")),
    (None, ("action must have shape (4,)",)),
    ({"u1": 0.0}, ("action must have shape (4,)",)),
    (["a", "b", "c", "d"], ("action must be 4 numbers",)),
    (np.array([None, 0, 0, 0], dtype=object), ("action must be finite",)),
    (np.array([1j, 0, 0, 0]), ("action must be 4 real numbers", "complex")),
]


@pytest.mark.parametrize("env_id", [POINT, ARM])
@pytest.mark.parametrize("action, fragments", STEP_CASES, ids=[str(i) for i in range(len(STEP_CASES))])
def test_bad_action_is_rejected_and_nothing_is_stepped(env_id, action, fragments):
    env = gym.make(env_id)
    env.reset(seed=1)
    inner = env.unwrapped
    before, obs_before = inner.state, inner.observation_buffer.copy()
    raises_naming(ValueError, lambda: env.step(action), *fragments)
    assert np.array_equal(inner.state, before)
    assert np.array_equal(inner.observation_buffer, obs_before)
    env.step(np.zeros(4, dtype=np.float32))  # the env is still usable


@pytest.mark.parametrize("env_id, action", [
    (POINT, np.array([5.0, -5.0, 1e300, -1e300])),
    (ARM, np.array([2.0, -3.0, 1e9, -1.0000001])),
])
def test_out_of_space_actions_are_clipped(env_id, action):
    """The documented behaviour: outside [-1, 1] is the same as the clipped action."""
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=3)
    b.reset(seed=3)
    out_a, out_b = a.step(action), b.step(np.clip(action, -1, 1).astype(np.float32))
    assert np.array_equal(out_a[0], out_b[0]) and out_a[1] == out_b[1]


RESET_CASES = [
    # (env, state, fragments): each names the field and the broken constraint
    (POINT, "abc", ("options['state'] must be 8 numbers",)),
    (POINT, {"x1": 0}, ("options['state'] must be 8 numbers",)),
    (POINT, [1.0, 2.0, 3.0], ("8 components", "(3,)")),
    (POINT, [np.nan] * 8, ("options['state'] must be finite",)),
    (POINT, [-12, 0, 0, 0, 20, 0, 0, 0], ("outside the domain", "V1 (object 1 vs target T2)", "> 0")),
    (ARM, [3.9, 0.0, 0.5, 0.0, 0.8, 0.0, 1.8, 0.0], ("outside the domain", "V5", "extension")),
    (ARM, [3.9, 0.0, 1.5, 0.0, 0.8, 0.0, 1.5, -1.5], ("outside the domain", "W6", "linear speed")),
]


@pytest.mark.parametrize("env_id, state, fragments", RESET_CASES,
                         ids=[f"{c[0][8:-3]}-{i}" for i, c in enumerate(RESET_CASES)])
def test_bad_reset_state_names_the_constraint(env_id, state, fragments):
    scenario = "example1" if env_id == POINT else "example3"
    env = gym.make(env_id, scenario=scenario)
    raises_naming(ValueError, lambda: env.reset(options={"state": state}), *fragments)
    venv = gym.make_vec(env_id, num_envs=2, scenario=scenario)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="options\\['state'\\]"):
        venv.reset(options={"state": state})


def test_reset_state_on_real_geometry_and_unknown_options():
    # objects of radius 4, 7 apart: outside every Liapunov disk (rap = 6), but the discs overlap
    fat = load_scenario("example1").replace(safety={"object_radius": 4.0})
    env = gym.make(POINT, scenario=fat)
    raises_naming(ValueError, lambda: env.reset(options={"state": [0, 0, 10, 0, 7, 0, 10, 0]}),
                  "violates the real geometry", "'collision'", "must be > 0")
    raises_naming(ValueError, lambda: env.reset(options={"stat": [0] * 8}),
                  "unknown reset option(s) ['stat']", "allowed: ['state']")
    env = gym.make(ARM, scenario="example3")
    raises_naming(ValueError, lambda: env.reset(options=[1]), "unknown reset option(s)")


# =============================================================================== vector env
VECTOR_CASES = [
    (np.zeros(4), ("actions must have shape (3, 4)", "(4,)")),
    (np.zeros((3, 5)), ("actions must have shape (3, 4)", "(3, 5)")),
    (np.full((3, 4), "a"), ("actions must be numbers", "<U1")),
    (np.full((3, 4), 1j), ("actions must be real numbers", "complex")),
    (np.array([[0, 0, 0, 0], [0, np.nan, 0, 0], [np.inf, 0, 0, 0]]),
     ("actions must be finite", "rows [1, 2]")),
]


@pytest.mark.parametrize("actions, fragments", VECTOR_CASES, ids=[str(i) for i in range(len(VECTOR_CASES))])
def test_vector_bad_actions_leave_every_row_untouched(actions, fragments):
    venv = gym.make_vec(ARM, num_envs=3)
    venv.reset(seed=0)
    before = venv.unwrapped.state
    raises_naming(ValueError, lambda: venv.step(actions), *fragments)
    assert np.array_equal(venv.unwrapped.state, before)


@pytest.mark.parametrize("seed", ["a", -1, [0, -2, 1], [0, 1, 2.5], 1.5])
def test_vector_bad_seeds(seed):
    venv = gym.make_vec(POINT, num_envs=3)
    raises_naming(ValueError, lambda: venv.reset(seed=seed),
                  "seed must be None, an integer >= 0 or a list of 3")


@pytest.mark.parametrize("mask", [[1, 0, 1], np.ones(2, dtype=bool), "all"])
def test_vector_bad_reset_mask(mask):
    venv = gym.make_vec(POINT, num_envs=3)
    venv.reset(seed=0)
    raises_naming(ValueError, lambda: venv.reset(options={"reset_mask": mask}),
                  "options['reset_mask'] must be a bool array of shape (3,)")


def test_vector_numpy_integer_seed_is_a_seed():
    a, b = gym.make_vec(POINT, num_envs=2), gym.make_vec(POINT, num_envs=2)
    assert np.array_equal(a.reset(seed=np.int64(7))[0], b.reset(seed=7)[0])


def test_vector_bad_state_row_is_named():
    venv = gym.make_vec(POINT, num_envs=3, scenario="example1")
    good = list(load_scenario("example1").initial_state)
    bad = [-12.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0.0]  # object 1 inside T2
    raises_naming(ValueError, lambda: venv.reset(options={"state": [good, good, bad]}),
                  "options['state'][2]", "V1")


# =============================================================================== PettingZoo
@pytest.mark.parametrize("actions, fragments", [
    ({"object_0": np.array([1j, 0]), "object_1": [0, 0]}, ("'object_0'", "2 numbers")),
    ({"object_0": None, "object_1": [0, 0]}, ("'object_0'", "2 numbers")),
    ({"object_1": [0, 0]}, ("missing live agent 'object_0'", "live agents:")),
    ({"object_0": [0, 0], "object_1": [0, 0], "object_2": [0, 0]},
     ("'object_2', which is not a live agent",)),
    ({0: [0, 0], 1: [0, 0]}, ("missing live agent 'object_0'",)),
    (np.zeros(4), ("actions must be a dict {agent: action}", "ndarray")),
])
def test_pettingzoo_bad_action_dicts(actions, fragments):
    env = two_point_v0.parallel_env(scenario="example1")
    env.reset(seed=0)
    before = env.centralised.state
    raises_naming(ValueError, lambda: env.step(actions), *fragments)
    assert np.array_equal(env.centralised.state, before)


def test_pettingzoo_bad_reset_state():
    env = two_arm_v0.parallel_env(scenario="example3")
    raises_naming(ValueError, lambda: env.reset(options={"state": "x"}),
                  "options['state'] must be 8 numbers")


# =============================================================================== the CLI
def findpath(cwd: Path, *argv: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m agents.cli argv`` in ``cwd``, as a user runs it."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    env.pop("FINDPATH_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "agents.cli", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def files_under(path: Path) -> set[str]:
    return {str(p.relative_to(path)) for p in path.rglob("*")}


def assert_one_line_error(proc, command: str, *fragments: str) -> None:
    err = proc.stderr
    assert proc.returncode == 2, (proc.returncode, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err[-2000:]
    assert lines[0].startswith(f"findpath {command}: error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


@pytest.fixture
def workdir(tmp_path):
    """A working directory holding one plain file, ``afile``, to pass where a directory belongs,
    and a broken random-distribution file."""
    (tmp_path / "afile").write_text("not a directory\n")
    write_yaml(tmp_path / "dist.yaml", edited(_random_raw(), ("sample", "initial_state", "low"), [30] * 8))
    # Example 1 over 0.2 time units: for the cases that (wrongly) run episodes before failing
    write_yaml(tmp_path / "short.yaml", {**load_scenario("example1").to_dict(), "t_final": 0.2})
    return tmp_path


def _cli_case(argv, fragments):
    return pytest.param(argv, fragments, id=" ".join(argv)[:60])


CLI_CASES = [
    _cli_case(["reproduce", "--out", "afile"], ["'afile' must be a directory"]),
    _cli_case(["reproduce", "--out", "afile/sub"], ["'afile/sub' must be a directory", "is a file"]),
    _cli_case(["eval", "--env", POINT, "--seed", "-1", "--episodes", "2"],
              ["seed must be None, an integer >= 0", "-1"]),
    _cli_case(["eval", "--env", POINT, "--scenario", "dist.yaml", "--episodes", "2"],
              ["sample.initial_state: low[0] = 30.0 must be <= high[0]"]),
    _cli_case(["eval", "--env", ARM, "--scenario", "example1", "--episodes", "2"],
              ["'point' scenario", "needs a 'arm' one"]),
    _cli_case(["eval", "--env", POINT, "--scenario", "short.yaml", "--n-envs", "0", "--episodes",
               "2"], ["--n-envs"]),
    _cli_case(["train", "--env", POINT, "-n", "64", "--out", "afile"], ["--out", "directory"]),
    _cli_case(["benchmark", "--algos", "ppo", "--envs", POINT, "--seeds", "1", "--out", "afile"],
              ["--out", "directory"]),
    _cli_case(["benchmark", "--algos", "ppo", "--envs", POINT, "--seeds", "1", "--timesteps", "-5",
               "--eval-episodes", "2", "--out", "res", "--runs-dir", "runs"], ["--timesteps"]),
    _cli_case(["benchmark", "--algos", "ppo", "--envs", POINT, "--jobs", "0", "--out", "res"],
              ["--jobs must be >= 1", "0"]),
    _cli_case(["train", "--env", POINT, "-n", "64", "--eval-freq", "0", "--out", "run"],
              ["--eval-freq must be >= 1"]),
    _cli_case(["expert-map", "--env", POINT, "--grid", "1", "5"], ["--grid", "at least 2 x 2"]),
    _cli_case(["expert-map", "--env", ARM, "--scenario", "random", "--grid", "2", "2"],
              ["'random' is a distribution, not a fixed scenario", "example3"]),
    _cli_case(["expert-map", "--env", POINT, "--scenario", "short.yaml", "--grid", "2", "2",
               "--x-range", "nan", "5"],
              ["--x-range"]),
    _cli_case(["expert-map", "--env", POINT, "--scenario", "short.yaml", "--grid", "2", "2",
               "--out", "afile"],
              ["--out", "directory"]),
]


@pytest.mark.parametrize("argv, fragments", CLI_CASES)
def test_cli_bad_input_is_one_line_and_writes_nothing(workdir, argv, fragments):
    before = files_under(workdir)
    proc = findpath(workdir, *argv)
    assert_one_line_error(proc, argv[0], *fragments)
    assert files_under(workdir) == before, "the failed command left files behind"


def test_cli_train_bad_scenario_leaves_no_run_directory(workdir):
    proc = findpath(workdir, "train", "--env", POINT, "-n", "64", "--scenario", "example3",
                    "--out", "run")
    assert_one_line_error(proc, "train", "'arm' scenario")
    assert not (workdir / "run").exists(), files_under(workdir / "run")


@pytest.mark.parametrize("argv, fragment", [
    (["reproduce", "--bogus"], "unrecognized arguments: --bogus"),
    (["eval", "--episodes", "many"], "argument --episodes: invalid int value: 'many'"),
    (["expert-map", "--grid", "5"], "argument --grid: expected 2 arguments"),
    (["fly"], "invalid choice: 'fly'"),
])
def test_cli_argparse_errors(workdir, argv, fragment):
    """argparse's own errors: usage, then one error line; exit 2, no traceback."""
    proc = findpath(workdir, *argv)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("findpath") and fragment in last, proc.stderr
    assert proc.stderr.lstrip().startswith("usage: findpath")
