"""Native vector versions of the environments: N scenarios stepped in one parallel numba call.

``gymnasium.make_vec("FindPath2Point-v0", num_envs=N)`` (the default ``vector_entry_point`` mode)
builds a :class:`FindPath2PointVectorEnv` (``FindPath2Arm-v0``, ``FindPathNPoint-v0``: their own
classes below, on their task kernels); every constructor keyword of the single env is
accepted (``scenario``, ``expert_in_the_loop``, ``residual_scale``, ``success_tolerance``,
``success_speed``, ``reward``). Row ``i`` is *exactly* the single env: the same task kernels
(:mod:`findpath_env.envs.task`), and per-row random generators seeded as
:class:`gymnasium.vector.SyncVectorEnv` seeds its sub-envs (``reset(seed=s)`` gives row ``i`` the
seed ``s + i``), so a vector env equals N single envs given the same seeds and actions.

**Autoreset: ``AutoresetMode.NEXT_STEP``** (Gymnasium's default, as ``SyncVectorEnv``): when row
``i`` terminates or truncates, its final observation and info are returned by that step; on the
*next* ``step`` the row is reset instead of stepped (its action is ignored), and that step returns
the reset observation with reward 0, ``terminated = truncated = False`` and the reset info.

Info is a dict of arrays with the single env's keys, in Gymnasium's vector layout (each key
``k`` with a boolean mask ``_k``; nested dicts for ``arrival_time`` and ``clearance``).

**Speed.** One ``step`` is one parallel numba call over the rows (:mod:`findpath_env.envs.task`;
a serial one when numba runs on one thread)
plus the autoreset of the rows that finished (their draws, one compiled admissibility test).
Every step writes fresh output arrays, and the observation, reward and info arrays it returns are
views of them: nothing is copied, and nothing a step returned is overwritten by a later one.
``benchmarks/bench_envs.py`` measures it against Gymnasium's CartPole-v1 vector env.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium.utils import seeding
import gymnasium as gym
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import batch_space

from findpath_env.envs.arm import FindPath2ArmEnv
from findpath_env.envs.base import FindPathEnv
from findpath_env.envs.npoint import FindPathNPointEnv
from findpath_env.envs.point import FindPath2PointEnv
from findpath_env.random_scenarios import MixtureScenario, RandomScenario
from findpath_env.scenario import Scenario


def _is_seed(s: Any) -> bool:
    return s is None or (isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 0)


def _checked_seed(seed: Any, n: int) -> int | list[int | None] | None:
    """``seed`` as ``None``, an int or a list of ``n`` ints / ``None``; a ``ValueError`` naming
    what is allowed otherwise (a str is not a list of seeds, a negative seed is no seed)."""
    allowed = f"seed must be None, an integer >= 0 or a list of {n} of them"
    if isinstance(seed, (list, tuple, np.ndarray)):
        seeds = list(seed)
        if not all(_is_seed(s) for s in seeds):
            raise ValueError(f"{allowed}, got {seed!r}")
        return [None if s is None else int(s) for s in seeds]
    if not _is_seed(seed):
        raise ValueError(f"{allowed}, got {seed!r}")
    return None if seed is None else int(seed)


class FindPathVectorEnv(VectorEnv):
    """N copies of a single env class (:attr:`single_env_class`) in one set of batch arrays."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}
    single_env_class: type[FindPathEnv] = FindPathEnv

    def __init__(self, num_envs: int = 1,
                 scenario: str | os.PathLike | Scenario | RandomScenario | MixtureScenario = "random", *,
                 render_mode: str | None = None, **kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the native vector env does not render; use a single env or "
                             "vectorization_mode='sync' for render_mode")
        #: one single env (public): it validates the configuration and holds the spaces and the
        #: scenario; :func:`template_env` finds it
        self.template = self.single_env_class(scenario, **kwargs)
        t = self.template
        self.num_envs = num_envs
        self.render_mode = None
        self.scenario, self.random_scenario, self.system = t.scenario, t.random_scenario, t.system
        self.config, self.expert_in_the_loop = t.config, t.expert_in_the_loop
        self.frame_skip = t.frame_skip
        self.control_bound = t.control_bound
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, num_envs)
        self.action_space = batch_space(t.action_space, num_envs)
        # the same kernels and config vector as the single env, built by the same public calls
        self._task = t.task
        b = self._task.buffers(num_envs)
        self._b = b
        b.bound[:] = self.control_bound
        b.params[:] = t.params  # the template's (until the first reset draws each row's)
        self._action_dim, self._state_dim = b.actions.shape[1], b.states.shape[1]
        self._cfg = self.config.vector()
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._all = np.ones(num_envs, dtype=np.bool_)
        self._violation_names = np.array(("",) + self._task.violation_names, dtype=object)
        self._no_violation = np.full(num_envs, "", dtype=object)  # index = code + 1
        self._objects = t.object_names
        self._columns = t.output_columns  # the task output's layout

    @property
    def state(self) -> np.ndarray:
        """Current states ``(N, n_state)`` in the paper's order (a copy)."""
        return self._b.states.copy()

    @property
    def params(self) -> np.ndarray:
        """The rows' parameter vectors ``(N, P)`` (a copy)."""
        return self._b.params.copy()

    @property
    def task_output(self) -> np.ndarray:
        """The task kernels' output ``(N, width)`` of the last reset/step, a read-only view. Its
        columns by name are ``c = template.output_columns``
        (:class:`~findpath_env.envs.task.OutputColumns`), the same names for every env (e.g.
        ``[:, c.distance]`` and ``[:, c.control]``). Each step writes a fresh array, so a view
        taken earlier keeps that step's values."""
        view = self._b.out.view()
        view.flags.writeable = False
        return view

    # ------------------------------------------------------------------ episodes
    def _new_episodes(self, rows: np.ndarray, states: np.ndarray | None = None) -> None:
        """Draw (random scenario) or copy (fixed) the rows' targets and initial states, then let
        the kernel start the episodes (writing the rows of ``obs`` and ``out``); ``states``
        (len(rows), n_state) overrides the initial states."""
        b = self._b
        b.params[rows], b.states[rows] = self.template.draw_episodes([self._rngs[i] for i in rows])
        if states is not None:
            for k, i in enumerate(rows):
                b.states[i] = self.template.checked_state(b.params[i], states[k],
                                                          f"options['state'][{k}]")
        self._task.reset(rows.astype(np.int64), b, self._cfg)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        seed = _checked_seed(seed, self.num_envs)
        super().reset(seed=seed if seed is None or isinstance(seed, int) else None)
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int, None or a list of {self.num_envs}, "
                                 f"got a list of {len(seeds)}")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        options = {} if options is None else options
        unknown = sorted(set(options) - {"state", "reset_mask"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; allowed: ['reset_mask', 'state']")
        rows = np.arange(self.num_envs)
        if "reset_mask" in options:  # Gymnasium's partial reset: only these rows start anew
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape "
                                 f"({self.num_envs},), got {mask.dtype} {mask.shape}")
            rows = np.flatnonzero(mask)
        states = None
        if "state" in options:
            m = self._state_dim
            try:
                s = np.asarray(options["state"], dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"options['state'] must be numbers of shape ({m},) or "
                                 f"({self.num_envs}, {m}), got {options['state']!r}") from None
            if s.shape not in ((m,), (self.num_envs, m)):
                raise ValueError(f"options['state'] must have shape ({m},) or ({self.num_envs}, "
                                 f"{m}), got {s.shape}")
            states = np.broadcast_to(s, (self.num_envs, m))[rows]
        # fresh output arrays, so that what earlier calls returned is never overwritten
        b = self._b
        b.obs, b.out = b.obs.copy(), b.out.copy()
        if rows.size:
            self._new_episodes(rows, states)
        self._autoreset[rows] = False
        return b.obs, self._infos()

    def step(self, actions):
        b = self._b
        a = np.asarray(actions)
        if a.shape != (self.num_envs, self._action_dim):
            raise ValueError(f"actions must have shape ({self.num_envs}, {self._action_dim}), "
                             f"got {a.shape}")
        if a.dtype.kind == "c":  # assigning would drop the imaginary part with a warning
            raise ValueError(f"actions must be real numbers, got dtype {a.dtype}")
        try:
            b.actions[:] = a
        except (TypeError, ValueError):
            raise ValueError(f"actions must be numbers, got dtype {a.dtype}") from None
        if not np.isfinite(b.actions).all():
            bad = ~np.isfinite(b.actions).all(axis=1)
            raise ValueError(f"actions must be finite; rows {np.flatnonzero(bad).tolist()} are not")
        # every row is written by this step (stepped or reset), so fresh uninitialised arrays do:
        # the returned observation and info arrays are then views, never overwritten later
        b.obs, b.out = np.empty_like(b.obs), np.empty_like(b.out)
        resets = np.flatnonzero(self._autoreset)
        if resets.size:
            self._new_episodes(resets)
            active = ~self._autoreset
        else:
            active = self._all
        self._task.step(b, self._cfg, active)
        out, cols = b.out, self._columns
        terminated = out[:, cols.terminated] > 0.0
        truncated = out[:, cols.truncated] > 0.0
        self._autoreset = terminated | truncated
        return b.obs, out[:, cols.reward], terminated, truncated, self._infos()

    def _infos(self) -> dict[str, Any]:
        """The rows' info in Gymnasium's vector layout (every row has every key: each key ``k``
        followed by its mask ``_k``, nested dicts alike); the arrays are views of this call's
        ``out``, which no later call writes."""
        entries = self._info_arrays(self._b.out)
        count = sum(1 + (len(v) if isinstance(v, dict) else 0) for v in entries.values())
        rows = iter(np.ones((count, self.num_envs), dtype=np.bool_))  # one allocation for all masks

        def masked(d: dict[str, Any]) -> dict[str, Any]:
            info: dict[str, Any] = {}
            for key, value in d.items():
                info[key] = masked(value) if isinstance(value, dict) else value
                info[f"_{key}"] = next(rows)
            return info

        return masked(entries)

    def _info_arrays(self, out: np.ndarray) -> dict[str, Any]:
        """The single env's info keys as arrays ``(N, ...)`` from the output rows ``out``."""
        return self.template.info_arrays(out, self._violations(out[:, self._columns.violation]))

    def _violations(self, codes: np.ndarray) -> np.ndarray:
        """Violation names ``(N,)`` (object array of str, ``""`` for none) from the codes; only
        the violated rows are looked up (object arrays cost a reference count per element)."""
        names = self._no_violation.copy()
        hit = np.flatnonzero(codes >= 0.0)
        if hit.size:
            names[hit] = self._violation_names[codes[hit].astype(np.intp) + 1]
        return names

    def close_extras(self, **kwargs: Any) -> None:
        self.template.close()


def template_env(env: Any) -> FindPathEnv:
    """The single :class:`FindPathEnv` that describes ``env`` (its scenario, configuration and
    spaces): ``env`` itself for a (wrapped) single env, the ``template`` of a (wrapped) native
    :class:`FindPathVectorEnv`, sub-env 0 of a Gymnasium ``SyncVectorEnv``; a ``ValueError``
    for anything else."""
    inner = env.unwrapped if isinstance(env, (gym.Env, VectorEnv)) else env
    if isinstance(inner, FindPathVectorEnv):
        inner = inner.template
    elif isinstance(inner, SyncVectorEnv):
        inner = inner.envs[0].unwrapped
    if not isinstance(inner, FindPathEnv):
        raise ValueError(f"needs a FindPath2Point-v0 / FindPath2Arm-v0 env or a FindPathNPoint-v0 "
                         f"one (single, native vector or SyncVectorEnv), got {type(inner).__name__}")
    return inner


class FindPath2PointVectorEnv(FindPathVectorEnv):
    """Native vector ``FindPath2Point-v0`` (see :mod:`findpath_env.envs.point`)."""

    single_env_class = FindPath2PointEnv


class FindPath2ArmVectorEnv(FindPathVectorEnv):
    """Native vector ``FindPath2Arm-v0`` (see :mod:`findpath_env.envs.arm`)."""

    single_env_class = FindPath2ArmEnv


class FindPathNPointVectorEnv(FindPathVectorEnv):
    """Native vector ``FindPathNPoint-v0`` (see :mod:`findpath_env.envs.npoint`):
    ``make_vec("FindPathNPoint-v0", num_envs=R, num_objects=N)``. Info arrays are ``(R,)``,
    ``distance`` and ``speed`` ``(R, N)``."""

    single_env_class = FindPathNPointEnv
