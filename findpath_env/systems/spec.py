"""What the layers above know about a system, in one frozen object per system.

Every system module (:mod:`~findpath_env.systems.point_masses.point`, :mod:`~findpath_env.systems.arms.arm`,
:mod:`~findpath_env.systems.point_masses.npoint`) ends with its ``SPEC``, a :class:`SystemSpec`;
:mod:`findpath_env.systems` registers them (``SPECS``, ``spec(name)``). Geometry, scenarios, the
task kernels, rendering, PettingZoo and the agents read a system's facts from its spec instead of
branching on its name, so adding a system is its maths module (with its spec), an env docstring
and its YAMLs.

The spec holds *data* (names, sizes, defaults, thresholds, labels) and *jitable functions of the
system's maths* (observation, speeds, clearances, target conditions). Code that belongs to a
higher layer (drawing, the task's reward, the scenario's YAML checks) stays in that layer and
reads the spec's data; that keeps the imports one way (``systems`` imports nothing of the
package but itself).

**Named parameter indices.** :func:`param_index` turns a ``PARAMS`` tuple into a namedtuple of
plain ints (``P = param_index(PARAMS)``; ``p[P.rap2]``). numba freezes a module-level namedtuple
of ints into the compiled code as constants, so a named index costs nothing at run time.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from types import MappingProxyType, ModuleType
from typing import Any, Callable, Mapping


def param_index(names: tuple[str, ...]) -> tuple:
    """A namedtuple ``P`` with ``P.<name> == names.index(name)`` for every parameter name (plain
    ints: usable as constants in numba code). Raises ``ValueError`` for a repeated or
    non-identifier name."""
    if len(set(names)) != len(names):
        raise ValueError(f"parameter names must be unique, got {names}")
    bad = [n for n in names if not n.isidentifier()]
    if bad:
        raise ValueError(f"parameter names must be identifiers, got {bad}")
    return namedtuple("ParamIndex", names)(*range(len(names)))


def _frozen(mapping: Mapping) -> Mapping:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True, eq=False)
class SystemSpec:
    """Everything the layers above the maths look up about one system.

    ``eq=False``: a spec is compared (and hashed) by identity, so it can key a registry.

    Fixed-size systems (the paper's two) give every field; the N-point family
    (:mod:`~findpath_env.systems.point_masses.npoint`) has per-N layouts, which its module computes from
    ``num_objects`` (``state_size = 0`` and empty layout fields mark such a family).
    """

    #: the name of the system: a Scenario's ``system`` and the envs' ``system_name``
    name: str
    #: the maths module (``dynamics``, ``liapunov``, ``expert_control``, ...)
    maths: ModuleType
    #: the state, control and parameter vectors' names (empty for a family); ``P`` the indices
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    params: tuple[str, ...]
    P: tuple
    #: the objects' names, in state order (``info`` keys, PettingZoo agents)
    object_names: tuple[str, ...]
    #: what the objects are called in figures ("object", "gripper")
    object_label: str
    #: the observation's entries, and the limit observations are clipped to (``[-lim, lim]``,
    #: far beyond anything the expert visits)
    observation_names: tuple[str, ...]
    observation_limit: float
    #: agent ``k``'s view of the centralised observation: ``(order, negated)`` for k >= 1 (agent
    #: 0 sees the observation as it is); ``obs[..., order] * sign`` puts its own block first
    agent_views: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    #: the real-geometry clearances, the task's (geometry plus e.g. an arena) and the
    #: ``Scenario.safety`` key whose radius they take
    clearance_names: tuple[str, ...]
    task_clearance_names: tuple[str, ...]
    safety_key: str
    #: ``Scenario.safety`` keys and their defaults
    safety_defaults: Mapping[str, float]
    #: the scenario YAML's ``parameters``: field -> (count, constraint), optional fields'
    #: defaults, and ``param_vector(fields) -> list`` in ``params`` order
    scenario_fields: Mapping[str, tuple[int, str]]
    scenario_defaults: Mapping[str, Any]
    #: conditions on the targets alone (``target_margins(p) -> tuple``, > 0 is admissible)
    target_condition_names: tuple[str, ...]
    target_condition_labels: Mapping[str, str]
    #: the envs' default ``(success_tolerance, success_speed)`` (the N-point family: its
    #: distribution's)
    success_defaults: tuple[float, float] | None
    #: an episode is trapped after ``trap_duration`` time units of every object slower than
    #: ``trap_speed`` away from its target (agents.metrics)
    trap_speed: float
    trap_duration: float
    #: the object count is the env keyword ``num_objects`` (MIN_OBJECTS..MAX_OBJECTS of the
    #: maths module): layouts come from the module per N, agent ``k``'s view is block ``k`` of
    #: the observation and alone determines the scene, frames draw N discs
    variable_objects: bool = False
    #: the registered Gymnasium id of the system's env
    env_id: str = ""
    #: ``"module:Class"`` of the id's env class, and the module of its PettingZoo env (empty:
    #: the env layer builds both from this spec, :mod:`findpath_env.envs.from_spec` and
    #: :mod:`findpath_env.pettingzoo.from_spec`: a system folder needs neither)
    env_entry_point: str = ""
    pettingzoo_module: str = ""
    #: the folder of the system's scenario YAMLs (``<name>_<tier>.yaml`` random tiers, fixed
    #: scenarios by file name); empty: the package's ``configs/scenarios`` and ``configs/paper``
    scenario_dir: str = ""
    #: render data (:mod:`findpath_env.render` draws from it): each base as (centre x, centre y,
    #: radius) parameter names (empty: none; with bases, frames show base-to-gripper segments),
    #: the parameter bounding the workspace around each base (a frame's fixed view), the moving
    #: antitarget disks' name and opacity, the number of instants a scene draws by default, the
    #: paths figure's axis labels
    bases: tuple[tuple[str, str, str], ...] = ()
    workspace_radius: str = ""
    moving_disk_name: str = ""
    moving_disk_alpha: float = 0.6
    scene_instants: int = 1
    scene_axis_labels: tuple[str, str] = ("x1 / y1", "x3 / y3")
    #: ``findpath expert-map``: object 1's grid coordinates are state entries 0 and 2, labelled
    #: ``position_labels``; ``map_ranges(parameters) -> (x_range, y_range)`` the default grid
    #: (``parameters``: the scenario's fields), ``map_periodic_x`` an angle (no endpoint)
    position_labels: tuple[str, str] = ("x1", "x3")
    map_ranges: Callable | None = None
    map_periodic_x: bool = False
    #: jitable functions of the system (None for a family that has its own kernels)
    observation: Callable | None = None
    speeds: Callable | None = None
    clearances: Callable | None = None
    task_clearances: Callable | None = None
    swept_collision: Callable | None = None
    target_margins: Callable | None = None
    #: NumPy: ``moving_disks(states (T, n), params (P,)) -> (centres (T, 2, 2), radii (T, 2))``,
    #: the moving antitargets as disks (drawn dashed);
    #: ``decode_observation(obs, params) -> states`` (writes the targets into ``params``); Python:
    #: ``param_vector(fields) -> list`` and ``check_parameters(fields) -> dict`` of extra fields
    moving_disks: Callable | None = None
    decode_observation: Callable | None = None
    param_vector: Callable | None = None
    check_parameters: Callable | None = None

    def __post_init__(self):
        for name in ("safety_defaults", "scenario_fields", "scenario_defaults",
                     "target_condition_labels"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def __repr__(self) -> str:
        return f"SystemSpec({self.name!r})"

    @property
    def state_size(self) -> int:
        """Length of the state vector (0 for a family with per-N layouts)."""
        return len(self.state_names)

    @property
    def n_observations(self) -> int:
        return len(self.observation_names)

    @property
    def n_controls(self) -> int:
        """Length of the control vector (0 for a family with per-N layouts)."""
        return len(self.control_names)

    @property
    def class_stem(self) -> str:
        """``FindPath2Point`` of the id ``FindPath2Point-v0``: the prefix of its env classes'
        names (``FindPath2PointEnv``, ``FindPath2PointVectorEnv``)."""
        return self.env_id.rsplit("-v", 1)[0]

    @property
    def agent_prefix(self) -> str:
        """What the agents are called before their index (``object`` of ``object_0``)."""
        return self.object_names[0].rpartition("_")[0] if self.object_names else "object"
