r"""``FindPathNPoint-v0``: N point masses (N = 2..8) find their targets around each other (the
paper's §3 for N objects, docs/npoint.md).

## Description

``num_objects`` point masses move in the plane (double integrators,
:mod:`findpath_env.systems.point_masses.npoint`). Each must reach its own target disk while avoiding the
other objects and their targets. Scenarios are drawn per episode from the seeded N-point
distribution (``configs/scenarios/npoint_random.yaml``, :mod:`findpath_env.npoint_scenarios`):
targets on a ring, every object's straight path blocked by another target, as in Example 1.
Everything else is ``FindPath2Point-v0``'s (:mod:`findpath_env.envs.point`), computed by the
one task kernel of every system (:mod:`findpath_env.envs.task`): one ``step`` is one decision of
``frame_skip`` RK4 steps, the same reward, success, violations and info. The decision interval is
5 RK4 steps (0.15 time units), as on the two-point tiers: held over 10 steps the expert enters
another object's target in a third to half of the episodes from N = 4 on, and then earns no
more than idling (docs/npoint.md#the-decision-interval).
With ``num_objects=2`` and the same scenario, state and actions the two envs
give the same trajectory, rewards and info bit for bit.

## In space

``dim=3`` (default 2) puts the objects in space (docs/npoint3d.md): states ``(x, x', y, y', z, z')``
per object, spherical targets and avoidance regions, a ball arena, scenarios from
``configs/scenarios/npoint3_random.yaml`` (targets on a sphere, every straight path blocked).
Everything below holds with ``dim`` numbers per vector: actions ``(3N,)``, views of
``3 (3N - 1)`` numbers (each 2-vector of the table a 3-vector), states of ``6N``.

## Action space

``Box(-1, 1, (2N,), float32)``: object ``k``'s normalised accelerations at ``2k, 2k + 1``,
scaled by the distribution's ``control_bound`` ``B`` (15) after clipping to ``[-1, 1]``. With
``expert_in_the_loop=True`` the action is a residual: ``clip(expert(s) + residual_scale B a,
-B, B)`` in every RK4 stage, a zero action is the closed loop.

## Observation space

``Box(-1000, 1000, (N (6N - 2),), float32)``: the N objects' views one after another (20 numbers
for N = 2, 140 for 5, 368 for 8). View ``k`` (``6N - 2`` numbers) is object ``k``'s, own block first:

| Offset in view k | Observation |
|---|---|
| 0, 1 | own position relative to own target, ``x_k - p_k`` |
| 2, 3 | own velocity ``v_k`` |
| ``4 + 6 (m - 1)`` + 0, 1 | object ``j = (k + m) mod N`` relative to it, ``x_j - x_k`` (its moving antitarget) |
| + 2, 3 | ``j``'s relative velocity ``v_j - v_k`` |
| + 4, 5 | it relative to ``j``'s target, ``x_k - p_j`` (its fixed antitarget) |

for ``m = 1 .. N - 1``. Every entry is a difference (translation invariant, in the arena's units:
tens), and each view alone determines the state up to a translation and all targets, so the task
is Markov (:func:`~findpath_env.systems.point_masses.npoint.decode_view`, which the expert uses).
``n_point_v0`` gives agent ``k`` exactly view ``k``.

## Rewards, episode end, info

As ``FindPath2Point-v0`` (:mod:`findpath_env.envs.task`): Liapunov potential shaping of the
N-object function, success bonus, violation penalty, control cost summed over the objects.
``terminated`` when every object is within ``success_tolerance`` (1.4) of its centre and slower
than ``success_speed`` (1.0), or on a violation: ``collision`` (object discs of
``object_radius`` 0.5), ``target`` (a centre inside another object's target), ``out_of_bounds``
(farther than the arena radius, ``ring radius + 33``, from the targets' centroid: 45 for N = 2),
``non_finite``; ``truncated`` at ``t_final`` (40). Info: ``is_success``, ``time``,
``substeps``, ``arrival_time`` (``{"object_0": .., "object_{N-1}": ..}``, ``inf`` before),
``distance`` and ``speed`` (``(N,)`` arrays: each object's distance to its target centre and
speed), ``clearance`` (``{"collision", "target", "out_of_bounds"}``), ``violation``,
``liapunov``, ``liapunov_rate``. The task output (``task_output``, the vector env's ``(R, width)``
buffer; layout ``output_columns``, :class:`~findpath_env.envs.task.OutputColumns`, the same names
as every env's) also holds the distances
(``[target_distances]``, ``N``) and the control applied at the step's start in action units
(``[control]``, ``2N``).

## Starting state

Drawn (seeded) from the distribution. ``reset(options={"state": s})`` starts from the state
``s`` (``4N`` numbers, object ``k`` at ``s[4k:4k+4] = (x, x', y, y')``) with the drawn targets,
validated: inside the Liapunov domain and clear on real geometry.

## Arguments

``gymnasium.make("FindPathNPoint-v0", num_objects=4, dim=2, scenario="random", frame_skip=None,
expert_in_the_loop=False, residual_scale=1.0, success_tolerance=None, success_speed=None,
reward=None, render_mode=None, residual_space="control", residual_gate="always")``, the residual
options as ``FindPath2Point-v0``'s; ``num_objects`` is an integer in 2..8, ``dim`` 2 or 3; ``scenario`` is
``"random"`` (the packaged distribution), a mapping or YAML path of overrides of its keys, or an
:class:`~findpath_env.npoint_scenarios.NPointDistribution`. ``make_vec`` (same keywords and
``num_envs``) builds the native vector env.
"""

from __future__ import annotations

import inspect
import os
from typing import Any, Mapping

import numpy as np

from findpath_env.envs.base import CONSTRUCTOR_KWARGS, RESIDUAL_KWARGS, FindPathEnv, task_config
from findpath_env.envs.task import RewardConfig
from findpath_env.npoint_scenarios import NPointDistribution, load_npoint_distribution
from findpath_env.scenario import ScenarioError
from findpath_env.systems.point_masses import npoint
from findpath_env.systems.point_masses.npoint import NPointSystem, check_dim, check_num_objects


def npoint_distribution(num_objects: int, scenario: Any, dim: int = 2) -> NPointDistribution:
    """The distribution of an env: ``"random"`` (the packaged one of ``dim`` dimensions),
    overrides (a mapping or YAML path) or a ready :class:`NPointDistribution` (for
    ``num_objects`` objects in ``dim`` dimensions)."""
    n = check_num_objects(num_objects)
    dim = check_dim(dim)
    if isinstance(scenario, NPointDistribution):
        if scenario.num_objects != n:
            raise ValueError(f"scenario is a distribution of {scenario.num_objects} objects, "
                             f"but num_objects={n}")
        if scenario.dim != dim:
            raise ValueError(f"scenario is a distribution of dim={scenario.dim}, but dim={dim} "
                             f"(allowed: a distribution of the env's dim)")
        return scenario
    if isinstance(scenario, str) and scenario == "random":
        return load_npoint_distribution(n, dim=dim)
    if isinstance(scenario, (Mapping, str, os.PathLike)):
        return load_npoint_distribution(n, scenario, dim=dim)
    raise ValueError(f"scenario must be 'random', a mapping or YAML path of overrides of "
                     f"npoint_random.yaml, or an NPointDistribution, got {type(scenario).__name__}")


class FindPathNPointEnv(FindPathEnv):
    __doc__ = __doc__
    system_name = npoint.NAME

    @classmethod
    def check_scenario(cls, scenario: Any, env_kwargs: dict[str, Any] | None = None) -> None:
        """As :meth:`FindPathEnv.check_scenario`: an N-point distribution for the
        ``num_objects`` and ``dim`` of ``env_kwargs`` (else the defaults)."""
        defaults = inspect.signature(cls).parameters
        kwargs = env_kwargs or {}
        npoint_distribution(kwargs.get("num_objects", defaults["num_objects"].default), scenario,
                            kwargs.get("dim", defaults["dim"].default))

    def __init__(self, scenario: str | os.PathLike | Mapping | NPointDistribution = "random", *,
                 num_objects: int = 4, dim: int = 2, frame_skip: int | None = None,
                 expert_in_the_loop: bool = False, residual_scale: float = 1.0,
                 success_tolerance: float | str | None = None, success_speed: float | None = None,
                 reward: RewardConfig | dict | None = None, render_mode: str | None = None,
                 residual_space: str = "control", residual_gate: str = "always", **unknown: Any):
        if unknown:
            raise TypeError(f"unknown keyword argument(s) {sorted(unknown)} for "
                            f"{type(self).__name__}; allowed: "
                            f"{sorted(CONSTRUCTOR_KWARGS + RESIDUAL_KWARGS + ('num_objects', 'dim'))}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.num_objects = n = check_num_objects(num_objects)
        self.dim = dim = check_dim(dim)
        self.distribution = self.scenario = npoint_distribution(n, scenario, dim)
        self.random_scenario = self.distribution
        self.system = NPointSystem(n, dim)
        d = self.distribution
        self.default_success = (d.success_tolerance, d.success_speed)
        self.config = task_config(
            self.system_name, d, expert_in_the_loop=expert_in_the_loop,
            residual_scale=residual_scale, success_tolerance=success_tolerance,
            success_speed=success_speed, reward=reward, defaults=self.default_success,
            frame_skip=d.frame_skip if frame_skip is None else frame_skip,
            residual_space=residual_space, residual_gate=residual_gate)
        self._base_params = d.base_params
        self._setup(self.system.kernel_maths, n_objects=n, n_params=npoint.n_params(n, dim),
                    n_obs=n * npoint.view_size(n, dim), base_params=d.base_params,
                    control_bound=np.full(dim * n, d.control_bound),
                    observation_limit=npoint.SPEC.observation_limit,
                    object_names=tuple(f"object_{k}" for k in range(n)))

    def _frame(self, params: np.ndarray, trail: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """The RGB frame of the N objects' scene (3-D axes in space)."""
        from findpath_env.render import render_npoint_frame

        return render_npoint_frame(params, trail, size=size)

    @property
    def base_params(self) -> np.ndarray:
        """The distribution's parameters at its nominal targets (the fixed entries are every
        episode's)."""
        return self._base_params

    # ------------------------------------------------------------------ episodes
    def draw_episodes(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """Parameters ``(k, P)`` and initial states ``(k, 2 dim N)``, one draw per generator."""
        return self.distribution.sample_each(rngs)

    def checked_state(self, params: np.ndarray, state, where: str) -> np.ndarray:
        """``state`` as ``(2 dim N,)`` float64 for an episode with ``params``, or a ``ScenarioError``
        (a ``ValueError``) naming the first failed condition: the shape, finiteness, the Liapunov
        domain (every ``T_ij, O_ij > 0``) or the real geometry (``collision``, ``target``)."""
        n, dim = self.num_objects, self.dim
        size = 2 * dim * n
        layout = ", ".join(f"{c}, {c}'" for c in npoint.AXES[:dim])
        where_n = f"num_objects={n}" + (f", dim={dim}" if dim != 2 else "")
        try:
            s = np.asarray(state, dtype=np.float64)
        except (TypeError, ValueError):
            raise ScenarioError(f"{where} must be {size} numbers ({layout} per object), "
                                f"got {state!r}") from None
        if s.shape != (size,):
            raise ScenarioError(f"{where} must have {size} components for {where_n} "
                                f"({layout} per object), got shape {s.shape}")
        if not np.all(np.isfinite(s)):
            raise ScenarioError(f"{where} must be finite, got {s.tolist()}")
        for name, v in zip(self.system.barrier_names, self.system.barriers(s, params).tolist()):
            if not v > 0:
                raise ScenarioError(f"{where} is outside the domain: {name} = {v:.6g}, must be > 0")
        margins = self.system.maths.clearances_into(s, s, params, self.distribution.object_radius, np.inf,
                                         np.empty(len(self._task.clearance_names)))
        for name, v in zip(self._task.clearance_names, margins):
            if not v > 0:
                raise ScenarioError(f"{where} violates the real geometry: clearance {name!r} = "
                                    f"{v:.6g}, must be > 0")
        return s

    # ------------------------------------------------------------------ gymnasium API
    def draw_episode(self) -> tuple[np.ndarray, np.ndarray]:
        """``(params, initial state)`` of a new episode: one draw of the N-point distribution
        (``FindPathEnv.reset`` does the rest)."""
        params, states = self.distribution.sample(self.np_random, 1)
        return params[0], states[0]
