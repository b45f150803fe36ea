"""Scenarios: what the world is (targets, bases, parameters, initial state, time), separated from
how it is stepped (:mod:`findpath_env.integrate`).

A :class:`Scenario` is immutable and always valid: it is built only through
:func:`Scenario.from_dict` (or :func:`load_scenario` for YAML), which checks every field and raises
a :class:`ScenarioError` (a ``ValueError``) naming the field and what is allowed.

YAML layout (``configs/paper/example3.yaml`` is a complete example)::

    name: example3
    system: arm                     # point | arm
    description: free text
    t_final: 30.0                   # simulated time [0, t_final]
    dt: 0.01                        # RK4 step
    arrival_tolerance: 0.001        # 'reached its target': within this distance of the centre
    initial_state: [x1, x2, x3, x4, y1, y2, y3, y4]
    parameters: {...}               # the system's parameters: its spec's scenario_fields
    control_bound: [u1, u2, v1, v2] # |control| bounds of the environments' action scaling
    frame_skip: 1                   # optional: the envs' default RK4 steps per decision
    safety: {...}                   # physical geometry for the real-geometry checks
    paper: {arrival_time: [t1, t2]} # optional: what the paper reports
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np
import yaml
from numba.extending import register_jitable

from findpath_env.systems import SYSTEMS, SystemSpec, get_system


class ScenarioError(ValueError):
    """A scenario field is missing, of the wrong type or out of its allowed range."""


# Each system's ``parameters`` fields (name -> (number of values, constraint); constraints:
# "pos" > 0, "nonneg" >= 0, "any"), their defaults and the ``safety`` keys are its spec's
# (``scenario_fields``, ``scenario_defaults``, ``safety_defaults``).
TOP_LEVEL = {
    "name", "system", "description", "t_final", "dt", "arrival_tolerance", "initial_state",
    "parameters", "control_bound", "frame_skip", "safety", "paper",
}
REQUIRED = {"name", "system", "t_final", "dt", "arrival_tolerance", "initial_state", "parameters",
            "control_bound"}


def check_number(value: Any, where: str) -> float:
    """``value`` as a finite float, else a :class:`ScenarioError` naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ScenarioError(f"{where} must be finite, got {value!r}")
    return float(value)


def check_numbers(value: Any, n: int, where: str, constraint: str = "any") -> tuple[float, ...]:
    """``value`` as ``n`` finite floats (one number if ``n == 1``, else a list of ``n``), each
    ``> 0`` (``constraint="pos"``), ``>= 0`` (``"nonneg"``) or anything (``"any"``); else a
    :class:`ScenarioError` naming ``where`` (and the index)."""
    if n == 1:
        values = (check_number(value, where),)
    else:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ScenarioError(f"{where} must be a list of {n} numbers, got {value!r}")
        values = tuple(check_number(v, f"{where}[{i}]") for i, v in enumerate(value))
    for i, v in enumerate(values):
        label = where if n == 1 else f"{where}[{i}]"
        if constraint == "pos" and not v > 0:
            raise ScenarioError(f"{label} must be > 0, got {v!r}")
        if constraint == "nonneg" and not v >= 0:
            raise ScenarioError(f"{label} must be >= 0, got {v!r}")
    return values


def step_count(t_final: float, dt: float) -> int:
    """RK4 steps of ``dt`` in ``[0, t_final]`` (the last one ends at or before ``t_final``)."""
    return int(math.floor(t_final / dt + 1e-9))


@register_jitable
def arrived(distance, tolerance):
    """Whether an object ``distance`` from its target centre has arrived: strictly closer than
    the scenario's ``arrival_tolerance`` (docs/corrections.md#arrival-tolerance). The one
    definition: the task kernels call it on floats (``info["arrival_time"]``), the reproduction
    on ``(T, 2)`` arrays (elementwise)."""
    return distance < tolerance


def check_frame_skip(frame_skip: Any, n_steps: int) -> int:
    """``frame_skip`` (RK4 steps per decision) as an int in ``[1, n_steps]``, or a
    ``ScenarioError`` naming that range (numpy integers pass, bools and floats do not)."""
    if isinstance(frame_skip, bool) or not isinstance(frame_skip, (int, np.integer)) or \
            not 1 <= frame_skip <= n_steps:
        raise ScenarioError(f"frame_skip must be an integer in [1, {n_steps}] (RK4 steps per "
                            f"decision; at most the episode's {n_steps} steps), got {frame_skip!r}")
    return int(frame_skip)


def check_mapping(value: Any, where: str) -> Mapping:
    """``value`` if it is a mapping, else a :class:`ScenarioError` naming ``where``."""
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where} must be a mapping, got {type(value).__name__}")
    return value


def check_known_keys(keys, allowed, where: str) -> None:
    """A :class:`ScenarioError` naming the keys of ``keys`` not in ``allowed`` (and listing
    ``allowed``), if there are any."""
    extra = sorted(set(keys) - set(allowed))
    if extra:
        raise ScenarioError(f"unknown key(s) {extra} in {where}; allowed: {sorted(allowed)}")


def _param_vector(system: str, prm: Mapping[str, Any]) -> np.ndarray:
    """The system's parameter vector (its spec's ``params`` order) from validated fields."""
    vec = np.array(get_system(system).spec.param_vector(prm), dtype=np.float64)
    vec.setflags(write=False)
    return vec


def _parameters(spec: SystemSpec, raw: Mapping) -> dict[str, Any]:
    fields = spec.scenario_fields
    check_known_keys(raw, set(fields) | set(spec.scenario_defaults), "parameters")
    prm: dict[str, Any] = dict(spec.scenario_defaults)
    prm.update(raw)
    out: dict[str, Any] = {}
    for name, (n, constraint) in fields.items():
        if name not in prm:
            raise ScenarioError(f"parameters.{name} is required ({n} number(s))")
        vals = check_numbers(prm[name], n, f"parameters.{name}", constraint)
        out[name] = vals[0] if n == 1 else vals
    if spec.check_parameters is not None:  # the system's own non-numeric fields and relations
        try:
            out.update(spec.check_parameters({**prm, **out}))
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
    # two targets must be disjoint, or one object's goal lies inside the other's antitarget
    gap = (math.dist(out["p1"], out["p2"]) - out["rp1"] - out["rp2"]
           if {"p1", "p2", "rp1", "rp2"} <= set(out) else math.inf)
    if not gap > 0:
        raise ScenarioError(f"parameters.p1/p2: targets overlap (centre distance minus radii = "
                            f"{gap:.6g}); the target disks must be disjoint")
    return out


# ---------------------------------------------------------------------- admissibility
@dataclass(frozen=True)
class Admissibility:
    """What makes a (state, parameters) pair admissible for one system: every margin of
    ``margins(s, p, radius)`` is ``> 0``. In order: the Liapunov antitarget functions
    (``kind`` "domain", :func:`findpath_env.systems.System.barriers`), the real-geometry
    clearances ("geometry", :mod:`findpath_env.geometry`; ``radius`` is the scenario's
    ``safety`` radius) and the conditions on the targets ("targets": disjoint and, for arms,
    within reach: the spec's ``target_margins``). ``margins`` is jitable and takes component
    tuples or arrays (the house style of :mod:`findpath_env.systems`), so the sampler's numba
    kernel and the NumPy checks run the same source."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    labels: Mapping[str, str]
    margins: Any

    @classmethod
    def of(cls, system: str) -> "Admissibility":
        spec = get_system(system).spec
        module = spec.maths
        barriers, clearances, targets = module.barriers, spec.clearances, spec.target_margins
        clearance_names = spec.clearance_names
        target_names, target_labels = spec.target_condition_names, spec.target_condition_labels

        @register_jitable
        def margins(s, p, radius):
            return barriers(s, p) + clearances(s, p, radius) + targets(p)

        return cls(
            names=(*module.BARRIERS, *clearance_names, *target_names),
            kinds=("domain",) * len(module.BARRIERS) + ("geometry",) * len(clearance_names)
            + ("targets",) * len(target_names),
            labels=MappingProxyType({**module.BARRIER_LABELS, **target_labels}),
            margins=margins)


@cache
def admissibility(system: str) -> Admissibility:
    """The :class:`Admissibility` of the fixed-layout system called ``system`` (built once)."""
    return Admissibility.of(get_system(system).name)


def state_layout(system: str) -> str:
    """How a state of ``system`` is written, for error messages: ``"4 numbers (x1, x2, y1,
    y2)"``."""
    names = get_system(system).state_names
    return f"{len(names)} numbers ({', '.join(names)})"


def admissibility_margins(system: str, states, params, radius: float) -> np.ndarray:
    """The margins ``(..., k)`` of :class:`Admissibility` (``admissibility(system).names``
    order) for ``states`` ``(..., S)`` and ``params`` ``(P,)`` or ``(..., P)``."""
    rule = admissibility(system)
    size = len(get_system(system).state_names)
    s = np.moveaxis(np.asarray(states, dtype=np.float64), -1, 0)
    p = np.moveaxis(np.asarray(params, dtype=np.float64), -1, 0)
    if s.shape[0] != size or p.shape[0] != len(get_system(system).param_names):
        raise ValueError(f"states must have shape (..., {size}) and params (..., "
                         f"{len(get_system(system).param_names)}), got {np.shape(states)} and "
                         f"{np.shape(params)}")
    return np.stack(np.broadcast_arrays(*rule.margins(s, p, float(radius))), axis=-1)


def admissible(system: str, states, params, radius: float) -> np.ndarray:
    """Boolean ``(...)``: ``states`` ``(..., S)`` are admissible initial states under ``params``
    (``(P,)`` or ``(..., P)``): inside the Liapunov domain, clear on real geometry (``radius``:
    the scenario's ``safety`` radius), the targets disjoint and (arms) within reach. The one
    definition: episode resets, the random tiers' sampler (its numba kernel compiles the same
    :class:`Admissibility` margins) and ``findpath expert-map`` use it."""
    return np.all(admissibility_margins(system, states, params, radius) > 0, axis=-1)


def check_admissible(system: str, state: np.ndarray, params: np.ndarray, radius: float,
                     where: str = "state") -> None:
    """A :class:`ScenarioError` naming the first condition of :func:`admissible` that the state
    ``(S,)`` fails under ``params`` ``(P,)``: the antitarget (with its label), the real-geometry
    clearance or the target condition, its value and that it must be > 0."""
    rule = admissibility(system)
    values = admissibility_margins(system, state, params, radius)
    for name, kind, v in zip(rule.names, rule.kinds, values.tolist()):
        if v > 0:
            continue
        if kind == "domain":
            raise ScenarioError(f"{where} is outside the domain: {name} ({rule.labels[name]}) = "
                                f"{v:.6g}, must be > 0")
        if kind == "geometry":
            raise ScenarioError(f"{where} violates the real geometry: clearance {name!r} = "
                                f"{v:.6g}, must be > 0")
        raise ScenarioError(f"parameters: the targets are not admissible: {name} "
                            f"({rule.labels[name]}) = {v:.6g}, must be > 0")


@dataclass(frozen=True)
class Scenario:
    """One fully specified, validated instance of a fixed-layout system."""

    name: str
    system: str
    t_final: float
    dt: float
    arrival_tolerance: float
    initial_state: tuple[float, ...]
    parameters: Mapping[str, Any]
    control_bound: tuple[float, ...]
    safety: Mapping[str, float]
    description: str = ""
    #: the environments' default decision interval (RK4 steps per decision): 1 on the paper
    #: examples, whose bound lets the expert command controls that holding would overshoot;
    #: set by the random tiers by measurement (configs/scenarios/*.yaml)
    frame_skip: int = 1
    paper: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    params: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "params", _param_vector(self.system, self.parameters))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "scenario") -> "Scenario":
        """Validate ``data`` (the YAML mapping) and build the scenario."""
        data = check_mapping(data, source)
        check_known_keys(data, TOP_LEVEL, source)
        missing = sorted(REQUIRED - set(data))
        if missing:
            raise ScenarioError(f"{source}: missing required key(s) {missing}")
        name = data["name"]
        if not isinstance(name, str) or not name:
            raise ScenarioError(f"name must be a non-empty string, got {name!r}")
        system = data["system"]
        if system not in SYSTEMS:
            raise ScenarioError(f"system must be one of {sorted(SYSTEMS)}, got {system!r}")
        spec = SYSTEMS[system].spec
        t_final = check_numbers(data["t_final"], 1, "t_final", "pos")[0]
        dt = check_numbers(data["dt"], 1, "dt", "pos")[0]
        if dt > t_final:
            raise ScenarioError(f"dt must be <= t_final ({t_final}), got {dt}")
        tol = check_numbers(data["arrival_tolerance"], 1, "arrival_tolerance", "pos")[0]
        prm = _parameters(spec, check_mapping(data["parameters"], "parameters"))
        bound = check_numbers(data["control_bound"], spec.n_controls, "control_bound", "pos")
        frame_skip = check_frame_skip(data.get("frame_skip", 1), step_count(t_final, dt))
        safety_raw = check_mapping(data.get("safety", {}), "safety")
        check_known_keys(safety_raw, spec.safety_defaults, "safety")
        safety = dict(spec.safety_defaults)
        for key, value in safety_raw.items():
            safety[key] = check_numbers(value, 1, f"safety.{key}", "nonneg")[0]
        description = data.get("description", "")
        if not isinstance(description, str):
            raise ScenarioError(f"description must be a string, got {type(description).__name__}")
        paper = dict(check_mapping(data.get("paper", {}), "paper"))
        state = check_numbers(data["initial_state"], spec.state_size, "initial_state")
        scenario = cls(
            name=name, system=system, t_final=t_final, dt=dt, arrival_tolerance=tol,
            initial_state=state, parameters=MappingProxyType(prm), control_bound=bound,
            safety=MappingProxyType(safety), description=description,
            paper=MappingProxyType(paper), frame_skip=frame_skip,
        )
        scenario.check_state(state, "initial_state")
        return scenario

    def replace(self, **changes) -> "Scenario":
        """A validated copy with top-level fields (or ``parameters={...}`` entries) changed."""
        data = self.to_dict()
        if "parameters" in changes:
            data["parameters"] = {**data["parameters"], **changes.pop("parameters")}
        data.update(changes)
        return Scenario.from_dict(data, source=self.name)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping that :meth:`from_dict` accepts (YAML-serialisable)."""
        plain = lambda v: list(v) if isinstance(v, tuple) else v  # noqa: E731
        return {
            "name": self.name, "system": self.system, "description": self.description,
            "t_final": self.t_final, "dt": self.dt, "arrival_tolerance": self.arrival_tolerance,
            "initial_state": list(self.initial_state),
            "parameters": {k: plain(v) for k, v in self.parameters.items()},
            "control_bound": list(self.control_bound), "frame_skip": self.frame_skip,
            "safety": dict(self.safety),
            "paper": dict(self.paper),
        }

    # ------------------------------------------------------------------ queries
    @property
    def n_steps(self) -> int:
        """Number of RK4 steps in ``[0, t_final]`` (the last one ends at or before t_final)."""
        return step_count(self.t_final, self.dt)

    @property
    def safety_radius(self) -> float:
        """The ``safety`` radius the real-geometry clearances use (``object_radius`` of point
        masses, ``link_radius`` of arms: the spec's ``safety_key``)."""
        return float(self.safety[get_system(self.system).spec.safety_key])

    @property
    def times(self) -> np.ndarray:
        """Sample times ``k dt``, ``k = 0..n_steps``."""
        return np.arange(self.n_steps + 1) * self.dt

    def check_state(self, state, where: str = "state") -> np.ndarray:
        """``state`` as a float64 ``(S,)`` array, or a ``ScenarioError`` naming the first
        condition of :func:`admissible` it fails (the antitarget or joint/speed limit it lies
        in, the real-geometry clearance it violates, or the targets' condition)."""
        layout = state_layout(self.system)
        size = len(get_system(self.system).state_names)
        try:
            s = np.asarray(state, dtype=np.float64)
        except (TypeError, ValueError):
            raise ScenarioError(f"{where} must be {layout}, got {state!r}") from None
        if s.shape != (size,):
            components = layout.replace(" numbers", " components", 1)
            raise ScenarioError(f"{where} must have {components}, got shape {s.shape}")
        if not np.all(np.isfinite(s)):
            raise ScenarioError(f"{where} must be finite, got {s.tolist()}")
        check_admissible(self.system, s, self.params, self.safety_radius, where)
        return s


# ---------------------------------------------------------------------- files
def config_dir() -> Path:
    """The installed ``configs/`` directory (paper examples, random distributions, hyperparams)."""
    return Path(str(resources.files("findpath_env.configs")))


PAPER_EXAMPLES = ("example1", "example2", "example3", "example4")


def scenario_folder(system: str) -> Path:
    """Where the random tiers of ``system`` live (``<system>_<tier>.yaml``): its spec's
    ``scenario_dir`` for a system folder that carries its own, else the package's
    ``configs/scenarios``."""
    spec = get_system(system).spec
    return Path(spec.scenario_dir) if spec.scenario_dir else config_dir() / "scenarios"


def load_yaml(path: str | os.PathLike, what: str = "scenario file") -> Any:
    """Parse a YAML file with clear errors for a missing, unreadable or malformed file."""
    p = Path(path)
    if not p.is_file():
        raise ScenarioError(f"{what} {str(p)!r} does not exist or is not a file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{what} {str(p)!r} cannot be read: {exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{what} {str(p)!r} is not valid YAML: {exc}") from None


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """A paper example by name (``"example1"``..``"example4"``) or a scenario YAML file."""
    if isinstance(name_or_path, str) and name_or_path in PAPER_EXAMPLES:
        path = config_dir() / "paper" / f"{name_or_path}.yaml"
    else:
        path = Path(name_or_path)
        if name_or_path == "random":  # only environments take a distribution
            raise ScenarioError(f"'random' is a distribution, not a fixed scenario; here a "
                                f"fixed one is needed: one of {list(PAPER_EXAMPLES)} or a path to "
                                f"a .yaml scenario file")
        if isinstance(name_or_path, str) and not path.suffix and not path.exists():
            raise ScenarioError(f"unknown scenario {name_or_path!r}; valid names: "
                                f"{list(PAPER_EXAMPLES)}, 'random' (environments only) or a path to a .yaml file")
    return Scenario.from_dict(load_yaml(path), source=str(path))
