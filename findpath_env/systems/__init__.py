"""The systems, one folder each, discovered by :mod:`~findpath_env.systems.registry`:
:mod:`~findpath_env.systems.point_masses` (the paper's Section 3: two point masses, ``point``, and
N of them, ``npoint``) and :mod:`~findpath_env.systems.arms` (Section 4, ``arm``).

:mod:`~findpath_env.systems.point_masses.point` and :mod:`~findpath_env.systems.arms.arm`
define the same functions (``dynamics``, ``terms``, ``barriers``, ``margins``, ``liapunov``,
``gradient``, ``expert_control``, ``gripper``, ``target_distance``) on component tuples.
:class:`System` exposes them on ``(..., S)`` state arrays (``S`` the spec's ``state_size``: 8 for both), batched over any leading shape, in pure
NumPy; :mod:`findpath_env.integrate` compiles the very same functions with numba for the fast
batched and single-state steppers.

Each system module ends with its :class:`~findpath_env.systems.spec.SystemSpec` (``SPEC``) and
its :class:`~findpath_env.systems.base.KernelMaths` (``KERNEL_MATHS``, what the one RK4 and the one
task kernel inline); its folder declares the specs (``SPECS``), :data:`SPECS` collects them and :func:`spec` looks one up: the rest of the package reads a
system's names, layouts, defaults and hooks from there instead of branching on its name.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Callable

import numpy as np

from findpath_env.systems.base import normalised_actions
from findpath_env.systems.registry import discover, folder_specs
from findpath_env.systems.spec import SystemSpec, param_index


def _components(a: np.ndarray, n: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}), got {a.shape}")
    return np.moveaxis(a, -1, 0)


class System:
    """Array interface over one system module: every method takes ``states`` of shape
    ``(..., S)`` (``S = spec.state_size``: 8 in the paper's order for both of its systems),
    controls ``(..., C)`` (``C = spec.n_controls``) and ``params`` of shape ``(P,)`` (one scenario) or
    ``(..., P)`` (one per state), and returns arrays with the same leading shape."""

    def __init__(self, module: ModuleType):
        self.module = module
        self.name: str = module.NAME
        self.spec: SystemSpec = module.SPEC
        self.state_names: tuple[str, ...] = module.STATE
        #: the maths the compiled kernels inline (:class:`findpath_env.integrate.Stepper`)
        self.kernel_maths = module.KERNEL_MATHS
        self.control_names: tuple[str, ...] = module.CONTROLS
        self.param_names: tuple[str, ...] = module.PARAMS
        self.barrier_names: tuple[str, ...] = module.BARRIERS
        self.barrier_labels: dict[str, str] = module.BARRIER_LABELS
        #: agent k's view ``(order, sign)`` of the observation (k >= 1; agent 0: identity):
        #: ``obs[..., order] * sign`` puts its own block first (the spec's ``agent_views``)
        self.views: tuple[tuple[np.ndarray, np.ndarray], ...] = tuple(
            (np.array(order), np.where(np.isin(np.arange(len(order)), list(negated)), -1.0, 1.0)
             .astype(np.float32)) for order, negated in self.spec.agent_views)

    def __repr__(self) -> str:
        return f"System({self.name!r})"

    def _call(self, fn: Callable, states, params, *extra) -> np.ndarray:
        s = _components(states, len(self.state_names), "states")
        p = _components(params, len(self.param_names), "params")
        out = fn(s, *extra, p)
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    def dynamics(self, states, controls, params) -> np.ndarray:
        """``f(s, u)``, shape ``(..., S)``; ``controls`` has shape ``(..., C)``."""
        u = _components(controls, len(self.control_names), "controls")
        return self._call(self.module.dynamics, states, params, u)

    def terms(self, states, params) -> np.ndarray:
        """``(..., 4 + nb)``: F, G, V0, W0 followed by the antitarget functions."""
        return self._call(self.module.terms, states, params)

    def barriers(self, states, params) -> np.ndarray:
        """Antitarget functions ``(..., nb)`` in ``barrier_names`` order (> 0 is admissible)."""
        return self._call(self.module.barriers, states, params)

    def margins(self, states, params) -> np.ndarray:
        """Signed geometric margins ``(..., nb)`` outside each antitarget."""
        return self._call(self.module.margins, states, params)

    def liapunov(self, states, params) -> np.ndarray:
        """L, shape ``(...)``."""
        return self._call(lambda s, p: (self.module.liapunov(s, p),), states, params)[..., 0]

    def gradient(self, states, params) -> np.ndarray:
        """Exact ``dL/ds``, shape ``(..., S)``."""
        return self._call(self.module.gradient, states, params)

    def expert_control(self, states, params) -> np.ndarray:
        """The Liapunov control law, shape ``(..., C)``."""
        return self._call(self.module.expert_control, states, params)

    def liapunov_rate(self, states, controls, params) -> np.ndarray:
        """``dL/dt = grad L . f(s, u)``, shape ``(...)``."""
        return np.sum(self.gradient(states, params) * self.dynamics(states, controls, params), axis=-1)

    def gripper(self, states, params) -> np.ndarray:
        """Positions of the objects / grippers ``(..., 2 K)``: (P0, P1, Q0, Q1) for two."""
        return self._call(self.module.gripper, states, params)

    def target_distance(self, states, params) -> np.ndarray:
        """Distance of each object / gripper to its own target centre, ``(..., 2)``."""
        return self._call(self.module.target_distance, states, params)

    def positions(self, states, params) -> np.ndarray:
        """Object / gripper positions ``(..., 2 K)``, object ``k`` at ``2k, 2k + 1`` (as every
        system's: the N point masses' :meth:`NPointSystem.positions`)."""
        return self.gripper(states, params)

    # ------------------------------------------------------------------ the expert on observations
    def decode_observation(self, obs: np.ndarray, base_params: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray]:
        """Paper-ordered states ``(..., S)`` and parameters ``(..., P)`` that reproduce ``obs``
        ``(..., n_obs)`` given the fixed parameters ``base_params`` ``(P,)`` (targets
        overwritten). Points are translation invariant, so the frame has ``p1`` at the origin;
        arms are decoded in the world frame from their (fixed) bases."""
        o = np.asarray(obs, dtype=np.float64)
        params = np.broadcast_to(np.asarray(base_params, dtype=np.float64),
                                 o.shape[:-1] + (len(base_params),)).copy()
        return self.spec.decode_observation(o, params), params

    def expert_actions(self, obs: np.ndarray, base_params: np.ndarray,
                       control_bound: np.ndarray) -> np.ndarray:
        """Normalised expert actions ``(..., C)`` float32 from centralised observations
        ``(..., n_obs)`` (:func:`normalised_actions` of the law on the decoded state)."""
        states, params = self.decode_observation(obs, base_params)
        with np.errstate(all="ignore"):
            u = self.expert_control(states, params)
        return normalised_actions(u, control_bound)

    def agent_observation(self, obs: np.ndarray, agent: int) -> np.ndarray:
        """``obs`` ``(..., n_obs)`` as seen by agent ``agent`` (0 or 1): its own object first.
        A view only permutes entries and flips signs: it is its own inverse."""
        if agent == 0:
            return obs
        order, sign = self.views[agent - 1]
        return obs[..., order] * sign

    def agent_views(self, n_obs: int) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
        """Per agent, ``(order, sign)`` with ``obs[order] * sign`` its view of the centralised
        observation (``None``: all of it / no sign flips)."""
        return [(None, None), *self.views]

    def agent_expert_actions(self, view: np.ndarray, agent: int, base_params: np.ndarray,
                             control_bound: np.ndarray) -> np.ndarray:
        """Agent ``agent``'s normalised expert actions ``(..., m)`` from its own view (``m``
        controls per object: 2 for both of the paper's systems)."""
        u = self.expert_actions(self.agent_observation(view, agent), base_params, control_bound)
        m = len(self.control_names) // len(self.spec.object_names)
        return u[..., m * agent:m * (agent + 1)]


#: every system's spec, by name: one folder per family, discovered (adding a system is adding
#: its folder)
SPECS: dict[str, SystemSpec] = {s.name: s for s in discover(__name__)}
#: the fixed-layout systems (``(..., S)`` states and a scenario YAML of named fields); the
#: N-point family's array interface is ``NPointSystem(n)``
SYSTEMS: dict[str, System] = {s.name: System(s.maths) for s in SPECS.values()
                              if not s.variable_objects}
POINT, ARM = SYSTEMS["point"], SYSTEMS["arm"]


def add_folder(package: str) -> tuple[SystemSpec, ...]:
    """Add the system folder ``package`` (an importable package that declares ``SPECS``, as the
    folders under :mod:`findpath_env.systems` do) to :data:`SPECS` and :data:`SYSTEMS`; its
    specs, in order. Adding a folder twice adds it once; a name another folder already holds is
    a ``ValueError`` naming it. :func:`findpath_env.register_systems` also registers the env
    ids."""
    specs = folder_specs(importlib.import_module(package))
    taken = [s.name for s in specs if SPECS.get(s.name, s) is not s]
    if taken:
        raise ValueError(f"system name(s) {taken} of {package} are already registered by "
                         f"another folder; names must be unique")
    for s in specs:
        SPECS[s.name] = s
        if not s.variable_objects and s.name not in SYSTEMS:
            SYSTEMS[s.name] = System(s.maths)
    return specs


def spec(name: str) -> SystemSpec:
    """The spec of the system called ``name`` (one of :data:`SPECS`)."""
    try:
        return SPECS[name]
    except KeyError:
        raise ValueError(f"system must be one of {sorted(SPECS)}, got {name!r}") from None


def get_system(name: str) -> System:
    """The fixed-layout system called ``name`` (one of :data:`SYSTEMS`)."""
    try:
        return SYSTEMS[name]
    except KeyError:
        raise ValueError(f"system must be one of {sorted(SYSTEMS)}, got {name!r}") from None


__all__ = ["ARM", "POINT", "SPECS", "SYSTEMS", "System", "SystemSpec", "add_folder", "get_system",
           "normalised_actions", "param_index", "spec"]
