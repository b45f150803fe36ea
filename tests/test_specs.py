"""Adding a system is spec-driven: every registered :class:`~findpath_env.systems.SystemSpec` is
consistent with its maths module, and nothing outside ``findpath_env/systems/`` branches on a
system's name or reads parameters by raw position (checked with :mod:`ast`, like
``tests/test_layers.py``)."""

from __future__ import annotations

import ast
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator
from numba import njit

import findpath_env  # noqa: F401  (registers the ids)
from findpath_env.scenario import PAPER_EXAMPLES, load_scenario
from findpath_env.systems import SPECS, SYSTEMS, param_index, spec
from findpath_env.systems.registry import discover

ROOT = Path(__file__).resolve().parents[1]
FIXED = [s for s in SPECS.values() if not s.variable_objects]
#: modules outside systems/ still allowed to spell a system's name, and why
NAME_ALLOWED: dict[str, str] = {}
#: modules outside systems/ still allowed a literal parameter position, and why
RAW_ALLOWED: dict[str, str] = {}


def _example(system_spec):
    """A fixed scenario of the system: a paper example, or one its folder carries."""
    for name in PAPER_EXAMPLES:
        sc = load_scenario(name)
        if sc.system == system_spec.name:
            return sc
    if system_spec.scenario_dir:
        for path in sorted(Path(system_spec.scenario_dir).glob(f"{system_spec.name}_*.yaml")):
            if not path.stem.startswith(f"{system_spec.name}_random"):
                return load_scenario(path)
    raise AssertionError(f"no fixed scenario of {system_spec.name}")


def test_registry_names_and_lookup():
    # the package's folders, and the test folder conftest.py registers
    assert {s.name for s in discover("findpath_env.systems")} == {"point", "arm", "npoint"}
    assert set(SPECS) == {"point", "arm", "npoint", "kinematic"}
    for name, s in SPECS.items():
        assert s.name == name == s.maths.NAME and spec(name) is s
    assert set(SYSTEMS) == {s.name for s in FIXED}
    with pytest.raises(ValueError, match="system must be one of"):
        spec("boat")


@pytest.mark.parametrize("s", FIXED, ids=lambda s: s.name)
def test_fixed_spec_matches_its_maths(s):
    m = s.maths
    assert s.state_size == len(m.STATE) and s.n_controls == len(m.CONTROLS)
    assert s.params == m.PARAMS and s.state_names == m.STATE and s.control_names == m.CONTROLS
    assert tuple(s.P._fields) == s.params and tuple(s.P) == tuple(range(len(s.params)))
    assert all(type(i) is int for i in s.P)
    sc = _example(s)
    assert len(sc.params) == len(s.params)  # param_vector builds the full layout
    assert set(s.scenario_defaults) <= set(s.scenario_fields) | set(s.scenario_defaults)
    state, p, r = np.array(sc.initial_state), sc.params, sc.safety_radius
    assert len(s.observation(state, p)) == s.n_observations == len(set(s.observation_names))
    c, tc = s.clearances(state, p, r), s.task_clearances(state, p, r, 1e9)
    assert len(c) == len(s.clearance_names) and len(tc) == len(s.task_clearance_names)
    assert s.task_clearance_names[:len(s.clearance_names)] == s.clearance_names
    assert tuple(tc[:len(c)]) == tuple(c)
    assert s.safety_key in s.safety_defaults and set(sc.safety) == set(s.safety_defaults)
    assert len(s.target_margins(p)) == len(s.target_condition_names)
    assert set(s.target_condition_labels) == set(s.target_condition_names)
    assert len(s.object_names) == len(s.speeds(state, p)) == len(m.target_distance(state, p))
    assert len(s.agent_views) == len(s.object_names) - 1
    for order, negated in s.agent_views:
        assert sorted(order) == list(range(s.n_observations)) and set(negated) <= set(order)
    for names in s.bases:
        assert set(names) <= set(s.params)
    assert s.workspace_radius in s.params or (s.workspace_radius == "" and not s.bases)
    centres, radii = s.moving_disks(state[None], p)
    assert centres.shape == (1, len(s.object_names), 2) and radii.shape == (1, len(s.object_names))
    assert s.trap_speed > 0 and s.trap_duration > 0 and min(s.success_defaults) > 0
    # the observation decodes to a state that observes the same
    params = np.array(p, dtype=np.float64)
    obs = np.array(s.observation(state, p))
    frame = params[None].copy()  # decoding writes the targets (points: p1 at the origin)
    decoded = s.decode_observation(obs[None], frame)
    np.testing.assert_allclose(s.observation(decoded[0], frame[0]), obs, atol=1e-12)


@pytest.mark.parametrize("s", list(SPECS.values()), ids=lambda s: s.name)
def test_spec_names_its_registered_env(s):
    env_class = load_env_creator(gym.spec(s.env_id).entry_point)
    assert env_class.system_name == s.name
    if s.variable_objects:
        assert s.maths.MIN_OBJECTS < s.maths.MAX_OBJECTS and s.params == ()


def test_named_indices_are_numba_constants():
    """``p[P.name]`` compiles to the same read as ``p[index]`` (numba freezes the namedtuple)."""
    P = param_index(("a", "b", "c"))

    @njit
    def read(p):
        return p[P.c] - p[P.a]

    assert read(np.array([1.0, 5.0, 7.0])) == 6.0
    with pytest.raises(ValueError, match="unique"):
        param_index(("a", "a"))
    with pytest.raises(ValueError, match="identifiers"):
        param_index(("a b",))


# ---------------------------------------------------------------------------- ast checks
def _outside_systems() -> list[Path]:
    return sorted(p for pkg in ("findpath_env", "agents") for p in (ROOT / pkg).rglob("*.py")
                  if "systems" not in p.relative_to(ROOT).parts)


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def name_literals(path: Path) -> list[int]:
    """Lines of ``path`` with a string literal (not a docstring) equal to a system's name."""
    tree = ast.parse(path.read_text(), str(path))
    docs = _docstrings(tree)
    return [node.lineno for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and node.value in SPECS and id(node) not in docs]


def raw_positions(path: Path) -> list[int]:
    """Lines of ``path`` that index a parameter vector (``p``, ``params``, ``base_params``) by an
    integer literal other than 0 (row 0 of a buffer) or slice it with literal bounds."""
    tree = ast.parse(path.read_text(), str(path))
    hits = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name)
                and node.value.id in ("p", "params", "base_params")):
            continue
        parts = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        for part in parts:
            bounds = [part.lower, part.upper] if isinstance(part, ast.Slice) else [part]
            if any(isinstance(b, ast.Constant) and isinstance(b.value, int) and b.value != 0
                   for b in bounds):
                hits.append(node.lineno)
    return hits


def _assert_clean(finder, allowed: dict[str, str], hint: str) -> None:
    """No module outside systems/ has a hit of ``finder`` unless ``allowed`` names it, and every
    module ``allowed`` names still has one (a stale entry fails, so the list only shrinks)."""
    found = {p.relative_to(ROOT).as_posix(): finder(p) for p in _outside_systems()}
    offenders = {f: lines for f, lines in found.items() if lines and f not in allowed}
    assert not offenders, f"{hint}: {offenders}"
    stale = [f for f in allowed if not found.get(f)]
    assert not stale, f"allowed but clean now, drop them from the allow-list: {stale}"


def test_no_system_name_literals_outside_systems():
    _assert_clean(name_literals, NAME_ALLOWED, "branch on the spec instead of a system's name")


def test_no_raw_parameter_positions_outside_systems():
    _assert_clean(raw_positions, RAW_ALLOWED, "use the spec's named indices (p[P.name])")


def test_the_checks_see_what_they_guard(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text('"""About "point" systems."""\nif system == "arm":\n    x = p[37]\n'
                   'y = params[..., 2:4]\nz = params[0]\n')
    assert name_literals(bad) == [2]
    assert sorted(raw_positions(bad)) == [3, 4]
