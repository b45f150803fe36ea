"""Seeded random distributions of scenarios around the paper's geometry.

A :class:`RandomScenario` is a base :class:`~findpath_env.scenario.Scenario` (a paper example:
every fixed parameter, the RK4 step, control bound, arrival tolerance, safety geometry) plus
uniform boxes for the target centres and the initial state. :meth:`RandomScenario.sample` draws
``n`` admissible samples at once as a parameter array ``(n, P)`` and a state array ``(n, S)``:
candidates are drawn in a batch and the inadmissible ones redrawn, so every sample lies outside
all Liapunov antitargets and joint/speed limits (``System.barriers > 0``), is clear on real
geometry (:mod:`findpath_env.geometry`) and, for arms, has both targets within reach.

YAML layout (``configs/scenarios/point_random.yaml`` is a complete, commented example)::

    name: point_random
    system: point
    base: example1                 # paper example name or path of a scenario YAML
    t_final: 40.0                  # optional override of the base's final time
    control_bound: [4 numbers]     # optional override of the base's action scaling
    frame_skip: 5                  # optional override of the base's decision interval
    parameters: {rap1: 16.0}       # optional overrides of the base's fixed parameters
    sample:
      parameters: {p1: {low: [..], high: [..]}, p2: {...}}   # only target centres
      initial_state: {low: [S numbers], high: [S numbers]}   # S = 8 for the paper's systems
    max_tries: 1000                # redraw rounds before a ScenarioError

A *mixture* draws each episode from one of several tiers of one system (``mixture:`` instead of
``base``/``sample``; ``configs/scenarios/point_random-mix.yaml``)::

    name: point_random-mix
    system: point
    mixture:
      - {tier: random, weight: 1}          # a packaged tier or a distribution YAML path
      - {tier: random-hard, weight: 1}

Its components must be one MDP: the same final time, RK4 step, control bound, decision interval,
arrival tolerance and safety geometry (a :class:`ScenarioError` names the first field that
differs), so one policy acts on all of them and is scored on each (:class:`MixtureScenario`).

Only the target centres can be sampled, because the environments' observation carries them and
nothing else: with anything else random the task would not be Markov for an agent (nor could the
expert recover its control law from the observation).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from findpath_env._numba import MATHS_STAMP, cached_kernel
from findpath_env.scenario import (
    Scenario, ScenarioError, admissibility, check_known_keys, check_mapping, check_numbers,
    load_scenario, load_yaml, scenario_folder,
)
from findpath_env.systems import SYSTEMS, get_system

#: sampled parameter field -> the names of its entries in the system's ``PARAMS``
SAMPLED_FIELDS = {"p1": ("p1c1", "p1c2"), "p2": ("p2c1", "p2c2")}
TOP_LEVEL = {"name", "system", "base", "description", "t_final", "control_bound", "frame_skip",
             "parameters", "sample", "max_tries"}
MIXTURE_TOP_LEVEL = {"name", "system", "description", "mixture"}
#: what the components of a mixture must share (one MDP): the base scenario's fields
MDP_FIELDS = ("t_final", "dt", "control_bound", "frame_skip", "arrival_tolerance", "safety")



def rejection_sample(n: int, draw, admissible, sizes: tuple[int, int], max_tries: int,
                     failure: str) -> tuple[np.ndarray, np.ndarray]:
    """``(params (n, P), states (n, S))``, ``sizes = (P, S)``, by rejection sampling:
    ``draw(todo)`` gives candidate ``(params, states)`` for the pending rows ``todo``, and
    ``admissible(states, params)`` keeps some; a row pending after ``max_tries`` rounds is a
    :class:`ScenarioError` with the message ``failure``."""
    params = np.empty((n, sizes[0]))
    states = np.empty((n, sizes[1]))
    todo = np.arange(n)
    for _ in range(max_tries):
        p, s = draw(todo)
        ok = admissible(s, p)
        params[todo[ok]], states[todo[ok]] = p[ok], s[ok]
        todo = todo[~ok]
        if todo.size == 0:
            return params, states
    raise ScenarioError(failure)

@dataclass(frozen=True)
class RandomScenario:
    """A seeded distribution of scenarios; build it with :func:`load_random_scenario`."""

    name: str
    base: Scenario
    param_low: np.ndarray   # (P,) lower bounds (= base value where not sampled)
    param_high: np.ndarray  # (P,)
    state_low: np.ndarray   # (S,): the system's state size
    state_high: np.ndarray  # (S,)
    max_tries: int = 1000
    description: str = ""

    @property
    def system(self) -> str:
        return self.base.system

    def _candidates(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parameters ``(k, P)`` and states ``(k, S)`` from uniforms ``u`` ``(k, P + S)`` in [0, 1)."""
        n_params = self.param_low.size
        return (self.param_low + (self.param_high - self.param_low) * u[:, :n_params],
                self.state_low + (self.state_high - self.state_low) * u[:, n_params:])

    def sample(self, rng: np.random.Generator, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """``n`` admissible samples: parameters ``(n, P)`` and initial states ``(n, S)``.
        Deterministic given ``rng``'s state; one batched draw per round, failed rows redrawn."""
        width = self.param_low.size + self.state_low.size
        return self._until_admissible(n, lambda todo: self._candidates(rng.random((todo.size, width))))

    def sample_each(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """One admissible sample per generator, ``(len(rngs), P)`` and ``(len(rngs), S)``: row
        ``k`` equals ``sample(rngs[k], 1)`` (the same draws in the same order), but admissibility
        is checked for all rows at once (the vector env's autoreset)."""
        width = self.param_low.size + self.state_low.size

        def draw(todo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            u = np.empty((todo.size, width))
            for j, k in enumerate(todo.tolist()):
                rngs[k].random(out=u[j])  # the same draws as rngs[k].random(width)
            return self._candidates(u)

        return self._until_admissible(len(rngs), draw)

    def _until_admissible(self, n: int, draw) -> tuple[np.ndarray, np.ndarray]:
        return rejection_sample(
            n, draw, self.admissible, (self.param_low.size, self.state_low.size), self.max_tries,
            f"{self.name}: no admissible sample in max_tries={self.max_tries} rounds; widen the "
            f"sample boxes or move them away from the antitargets")

    def admissible(self, states: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Boolean ``(n,)`` for states ``(n, S)`` and parameters ``(n, P)``:
        :func:`findpath_env.scenario.admissible` with this distribution's safety radius (inside
        the Liapunov domain, clear on real geometry, targets disjoint and, arms, reachable), on
        a compiled kernel."""
        states = np.ascontiguousarray(states, dtype=np.float64)
        params = np.ascontiguousarray(params, dtype=np.float64)
        ok = np.empty(states.shape[0], dtype=np.bool_)
        _admissible_rows(self.system)(states, params, self.base.safety_radius, ok)
        return ok


@dataclass(frozen=True)
class MixtureScenario:
    """Episodes drawn from one of several :class:`RandomScenario` s of one system (build it with
    :func:`load_random_scenario` from a ``mixture:`` YAML): one uniform picks the component by
    ``weights``, then the component draws as it would alone. The components are one MDP (the
    same :data:`MDP_FIELDS`), so :attr:`base` is the first one's base for everything but the
    fixed parameters, which may differ between components (:attr:`hidden_parameters`)."""

    name: str
    components: tuple[RandomScenario, ...]
    weights: np.ndarray          # (K,), summing to 1
    description: str = ""

    @property
    def system(self) -> str:
        return self.components[0].system

    @property
    def base(self) -> Scenario:
        return self.components[0].base

    @property
    def hidden_parameters(self) -> tuple[str, ...]:
        """Fixed (not sampled) parameters whose value differs between components: the
        observation does not carry them, so an expert that decodes observations with one
        parameter vector cannot act on this distribution (the env's own expert, which reads the
        episode's parameters, can)."""
        names = get_system(self.system).param_names
        fixed = [np.where(c.param_low == c.param_high, c.param_low, np.nan) for c in self.components]
        return tuple(n for i, n in enumerate(names)
                     if not any(np.isnan(f[i]) for f in fixed)
                     and any(f[i] != fixed[0][i] for f in fixed[1:]))

    def _pick(self, u: np.ndarray) -> np.ndarray:
        """Component index of each uniform in ``u``."""
        return np.minimum(np.searchsorted(np.cumsum(self.weights), u, side="right"),
                          len(self.components) - 1)

    def _by_component(self, which: np.ndarray, draw) -> tuple[np.ndarray, np.ndarray]:
        """Parameters ``(n, P)`` and states ``(n, S)`` of rows picked ``which``: component
        ``k``'s rows from ``draw(component, rows)``, in component order."""
        params = np.empty((len(which), self.components[0].param_low.size))
        states = np.empty((len(which), self.components[0].state_low.size))
        for k, component in enumerate(self.components):
            rows = np.flatnonzero(which == k)
            if rows.size:
                params[rows], states[rows] = draw(component, rows)
        return params, states

    def sample(self, rng: np.random.Generator, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """``n`` samples ``(n, P)``, ``(n, S)``: ``n`` component picks, then each component's
        rows drawn by :meth:`RandomScenario.sample` in component order."""
        return self._by_component(self._pick(rng.random(n)),
                                  lambda component, rows: component.sample(rng, rows.size))

    def sample_each(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """One sample per generator; row ``k`` equals ``sample(rngs[k], 1)``."""
        return self._by_component(
            self._pick(np.array([rng.random() for rng in rngs])),
            lambda component, rows: component.sample_each([rngs[j] for j in rows]))

    def admissible(self, states: np.ndarray, params: np.ndarray) -> np.ndarray:
        """As :meth:`RandomScenario.admissible` (the components share the safety geometry)."""
        return self.components[0].admissible(states, params)


def mixture_from_dict(data: Mapping[str, Any], source: str = "mixture") -> MixtureScenario:
    """Validate a ``mixture:`` mapping (the YAML) and build the :class:`MixtureScenario`."""
    data = check_mapping(data, source)
    check_known_keys(data, MIXTURE_TOP_LEVEL, source)
    for key in ("name", "system", "mixture"):
        if key not in data:
            raise ScenarioError(f"{source}: missing required key {key!r}")
    name, system = data["name"], data["system"]
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"name must be a non-empty string, got {name!r}")
    get_system(system)
    raw = data["mixture"]
    if not isinstance(raw, list) or len(raw) < 2:
        raise ScenarioError(f"mixture must be a list of at least 2 components "
                            f"({{tier: ..., weight: ...}}), got {raw!r}")
    components, weights = [], []
    for i, entry in enumerate(raw):
        where = f"mixture[{i}]"
        entry = check_mapping(entry, where)
        check_known_keys(entry, {"tier", "weight"}, where)
        if not isinstance(entry.get("tier"), str):
            raise ScenarioError(f"{where}.tier must be a tier name of the {system!r} system or a "
                                f"distribution YAML path, got {entry.get('tier')!r}")
        tier = entry["tier"]
        path = Path(tier)
        if not path.is_absolute() and path.suffix in (".yaml", ".yml") and source != "mixture":
            path = Path(source).parent / path
        component = (load_random_scenario(path) if path.suffix in (".yaml", ".yml")
                     else load_random_scenario(system, tier))
        if not isinstance(component, RandomScenario):
            raise ScenarioError(f"{where}.tier {tier!r} is itself a mixture; list its components")
        if component.system != system:
            raise ScenarioError(f"{where}.tier {tier!r} is a {component.system!r} distribution; "
                                f"this mixture is {system!r}")
        weights.append(check_numbers(entry.get("weight", 1.0), 1, f"{where}.weight", "pos")[0])
        components.append(component)
    first = components[0].base
    for i, component in enumerate(components[1:], start=1):
        for key in MDP_FIELDS:
            a, b = getattr(first, key), getattr(component.base, key)
            if (dict(a) if key == "safety" else a) != (dict(b) if key == "safety" else b):
                raise ScenarioError(
                    f"mixture[{i}] ({component.name}) has {key} = {b!r} but mixture[0] "
                    f"({components[0].name}) has {a!r}: a mixture's components must be one MDP "
                    f"(the same {', '.join(MDP_FIELDS)})")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(f"description must be a string, got {type(description).__name__}")
    w = np.array(weights)
    return MixtureScenario(name=name, components=tuple(components), weights=w / w.sum(),
                           description=description)


#: what a random ``scenario=`` resolves to: one distribution or a mixture of them
Distribution = (RandomScenario, MixtureScenario)


def _compile_admissible(name: str):
    """:func:`findpath_env.scenario.admissible` of one system as a serial numba kernel over rows:
    the autoreset of a vector env tests a few dozen candidates per step, where NumPy's per-call
    overhead on tiny arrays would cost more than the test itself. It compiles the same
    :class:`~findpath_env.scenario.Admissibility` margins as the NumPy function."""
    margins = admissibility(name).margins
    # in the closure: keys the numba cache on the maths (_numba.py; a folder outside the package
    # adds its own sources' stamp to its tag)
    build = get_system(name).kernel_maths.tag
    tag = f"{build}_{MATHS_STAMP}"

    @cached_kernel(build)
    def admissible_rows(states, params, radius, ok):
        if len(tag) == 0:
            return
        for i in range(states.shape[0]):
            s = states[i]  # the maths index it as they index a tuple of floats
            good = True
            for m in margins(s, params[i], radius):
                good = good and m > 0.0
            ok[i] = good

    return admissible_rows


#: the compiled admissibility test of a system, built on first use
_admissible_rows = cache(_compile_admissible)


def _box(raw: Any, n: int, where: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    raw = check_mapping(raw, where)
    check_known_keys(raw, {"low", "high"}, where)
    for key in ("low", "high"):
        if key not in raw:
            raise ScenarioError(f"{where}.{key} is required ({n} numbers)")
    low = check_numbers(raw["low"], n, f"{where}.low")
    high = check_numbers(raw["high"], n, f"{where}.high")
    for i, (a, b) in enumerate(zip(low, high)):
        if not a <= b:
            raise ScenarioError(f"{where}: low[{i}] = {a} must be <= high[{i}] = {b}")
    return low, high


def random_scenario_from_dict(data: Mapping[str, Any], source: str = "random scenario") -> RandomScenario:
    """Validate a random-distribution mapping (the YAML) and build the :class:`RandomScenario`."""
    data = check_mapping(data, source)
    check_known_keys(data, TOP_LEVEL, source)
    for key in ("name", "system", "base", "sample"):
        if key not in data:
            raise ScenarioError(f"{source}: missing required key {key!r}")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"name must be a non-empty string, got {name!r}")
    base = load_scenario(_beside(data["base"], source))
    if base.system != data["system"]:
        raise ScenarioError(f"base {data['base']!r} is a {base.system!r} scenario but system is "
                            f"{data['system']!r}")
    spec = get_system(base.system).spec
    if "t_final" in data:
        base = base.replace(t_final=check_numbers(data["t_final"], 1, "t_final", "pos")[0])
    if "control_bound" in data:
        base = base.replace(control_bound=list(check_numbers(
            data["control_bound"], spec.n_controls, "control_bound", "pos")))
    if "frame_skip" in data:
        base = base.replace(frame_skip=data["frame_skip"])  # validated by Scenario.from_dict
    if "parameters" in data:  # fixed (not sampled) parameters of the base, validated by it
        base = base.replace(parameters=dict(check_mapping(data["parameters"], "parameters")))
    size = spec.state_size
    sample = check_mapping(data["sample"], "sample")
    check_known_keys(sample, {"parameters", "initial_state"}, "sample")
    if "initial_state" not in sample:
        raise ScenarioError(f"sample.initial_state is required (low and high, {size} numbers each)")
    s_low, s_high = _box(sample["initial_state"], size, "sample.initial_state")
    p_low, p_high = base.params.copy(), base.params.copy()
    sampled = check_mapping(sample.get("parameters", {}), "sample.parameters")
    targets = {f: n for f, n in SAMPLED_FIELDS.items() if f in spec.scenario_fields}
    check_known_keys(sampled, targets, "sample.parameters")
    P = spec.P
    for field, names in targets.items():
        if field in sampled:
            low, high = _box(sampled[field], len(names), f"sample.parameters.{field}")
            idx = [getattr(P, name) for name in names]
            p_low[idx], p_high[idx] = low, high
    max_tries = data.get("max_tries", 1000)
    if isinstance(max_tries, bool) or not isinstance(max_tries, int) or max_tries < 1:
        raise ScenarioError(f"max_tries must be an integer >= 1, got {max_tries!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(f"description must be a string, got {type(description).__name__}")
    for arr in (p_low, p_high):
        arr.setflags(write=False)
    return RandomScenario(
        name=name, base=base, param_low=p_low, param_high=p_high,
        state_low=np.array(s_low), state_high=np.array(s_high), max_tries=max_tries,
        description=description,
    )


def tiers(system: str) -> tuple[str, ...]:
    """The packaged difficulty tiers of ``system``: ``"random"`` (the default distribution) and
    ``"random-hard"`` (where the expert gets trapped), one ``<system>_<tier>.yaml`` each in its
    :func:`~findpath_env.scenario.scenario_folder` (``configs/scenarios`` for the paper's
    systems)."""
    prefix = f"{system}_"  # a tier's name starts with "random"; other files are fixed scenarios
    return tuple(sorted(p.stem[len(prefix):]
                        for p in scenario_folder(system).glob(f"{prefix}random*.yaml")))


def _beside(base: Any, source: str) -> Any:
    """A relative ``base:`` path of a distribution file, read beside that file when it is there
    (a system folder's tiers name its fixed scenario by file name); else as given (a paper
    example's name, a path from the working directory)."""
    if isinstance(base, str) and base.endswith((".yaml", ".yml")) and not Path(base).is_absolute():
        beside = Path(source).parent / base
        if beside.is_file():
            return beside
    return base


def load_random_scenario(name_or_path: str | os.PathLike, tier: str = "random"
                         ) -> RandomScenario | MixtureScenario:
    """``"point"``/``"arm"`` with a ``tier`` (the packaged
    ``configs/scenarios/<system>_<tier>.yaml``, see :func:`tiers`) or a path; a ``mixture:``
    file gives a :class:`MixtureScenario`."""
    if name_or_path in SYSTEMS:
        if tier not in tiers(name_or_path):
            raise ScenarioError(f"unknown tier {tier!r} for the {name_or_path!r} system; valid: "
                                f"{list(tiers(name_or_path))}")
        path = scenario_folder(name_or_path) / f"{name_or_path}_{tier}.yaml"
    else:
        path = Path(name_or_path)
    data = load_yaml(path, "random scenario file")
    if isinstance(data, Mapping) and "mixture" in data:
        return mixture_from_dict(data, source=str(path))
    return random_scenario_from_dict(data, source=str(path))


def is_random_scenario_file(data: Any) -> bool:
    """Whether a parsed YAML mapping describes a distribution (has ``base`` or ``sample``, keys
    no fixed scenario has: with one of them missing, the error should be the distribution's
    "missing required key", not the fixed scenario's "unknown key(s) ['sample']")."""
    return isinstance(data, Mapping) and ("sample" in data or "base" in data or "mixture" in data)


def resolve_scenario(scenario: str | os.PathLike | Scenario | RandomScenario | MixtureScenario,
                     system: str) -> Scenario | RandomScenario | MixtureScenario:
    """What an environment's ``scenario=`` argument names: a tier (``"random"``, the packaged
    default distribution of ``system``, or ``"random-hard"``, see :func:`tiers`), a paper example
    name, a scenario or distribution YAML path, or
    a ready :class:`Scenario` / :class:`RandomScenario`. Checks that it is a ``system`` scenario."""
    if isinstance(scenario, (Scenario, *Distribution)):
        resolved = scenario
    elif isinstance(scenario, str) and scenario.startswith("random") and \
            not scenario.endswith((".yaml", ".yml")):
        resolved = load_random_scenario(system, tier=scenario)  # a tier name
    elif isinstance(scenario, (str, os.PathLike)):
        path = Path(scenario)
        if path.suffix in (".yaml", ".yml") and path.is_file() and \
                is_random_scenario_file(load_yaml(path)):
            resolved = load_random_scenario(path)
        else:
            resolved = load_scenario(scenario)
    else:
        raise ScenarioError(f"scenario must be a name, a path, a Scenario or a RandomScenario, "
                            f"got {type(scenario).__name__}")
    if resolved.system != system:
        raise ScenarioError(f"scenario {resolved.name!r} is a {resolved.system!r} scenario; this "
                            f"environment needs a {system!r} one")
    return resolved
