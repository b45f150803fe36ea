"""The one single environment class of every system: construction, the fast step through the
task kernels (:mod:`findpath_env.envs.task`, one kernel for every system), reset, info and
rendering. The ids' documentation (spaces, observation layout, bounds) lives in
:mod:`~findpath_env.envs.point`, :mod:`~findpath_env.envs.arm` and
:mod:`~findpath_env.envs.npoint`, whose classes only choose the system, its scenarios and its
documentation."""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from findpath_env.envs.task import O, OutputColumns, RewardConfig, TaskConfig, get_task
from findpath_env.random_scenarios import (
    Distribution, MixtureScenario, RandomScenario, resolve_scenario,
)
from findpath_env.scenario import Scenario
from findpath_env.systems import get_system
from findpath_env.systems import spec as get_spec


def task_config(system: str, base: Scenario | Any, *, expert_in_the_loop: bool, residual_scale: float,
                success_tolerance: float | str | None, success_speed: float | None,
                reward: RewardConfig | dict | None, defaults: tuple[float, float],
                frame_skip: int, residual_space: str = "control",
                residual_gate: str = "always") -> TaskConfig:
    """The validated :class:`TaskConfig` of an env; ``defaults`` = (success tolerance, speed) of
    the system, ``success_tolerance="scenario"`` takes the scenario's arrival tolerance. ``base``
    is a :class:`Scenario` (the arena from its ``safety`` mapping) or anything else with ``dt``,
    ``n_steps``, ``arrival_tolerance``, ``safety_radius`` and ``arena_radius`` (an N-point
    distribution). A gated residual (``residual_gate="stalled"``) waits for the system's trap
    thresholds (its spec's ``trap_speed`` and ``trap_duration``: the stall the evaluation calls a
    trap)."""
    # a bool, not anything truthy: bool("no") would silently switch the expert on
    if not isinstance(expert_in_the_loop, (bool, np.bool_)):
        raise ValueError(f"expert_in_the_loop must be True or False, got {expert_in_the_loop!r}")
    if success_tolerance == "scenario":
        success_tolerance = base.arrival_tolerance
    elif success_tolerance is None:
        success_tolerance = defaults[0]
    return TaskConfig(
        system=system, dt=base.dt, max_steps=base.n_steps, arrival_tolerance=base.arrival_tolerance,
        safety_radius=base.safety_radius,
        success_tolerance=success_tolerance,
        success_speed=defaults[1] if success_speed is None else success_speed,
        expert_in_the_loop=bool(expert_in_the_loop), residual_scale=residual_scale,
        reward=RewardConfig.from_kwargs(reward), frame_skip=frame_skip,
        residual_space=residual_space, residual_gate=residual_gate,
        gate_speed=get_spec(system).trap_speed, gate_duration=get_spec(system).trap_duration,
        arena_radius=float(base.safety.get("arena_radius", np.inf) if isinstance(base, Scenario)
                           else base.arena_radius),
    )


def scenario_state(base: Scenario, params: np.ndarray, state, where: str) -> np.ndarray:
    """``state`` validated against the episode's parameters (``base`` with the episode's targets)
    by :meth:`Scenario.check_state` (:func:`findpath_env.scenario.admissible`: the Liapunov
    domain, real geometry and the targets)."""
    if not np.array_equal(params, base.params):
        P = get_system(base.system).spec.P
        base = base.replace(parameters={"p1": [float(params[P.p1c1]), float(params[P.p1c2])],
                                        "p2": [float(params[P.p2c1]), float(params[P.p2c2])]})
    return base.check_state(state, where)


#: the keyword arguments of every findpath env (and of the vector envs besides ``num_envs``)
CONSTRUCTOR_KWARGS = ("scenario", "frame_skip", "expert_in_the_loop", "residual_scale",
                      "success_tolerance", "success_speed", "reward", "render_mode")
#: further keyword arguments every env takes
RESIDUAL_KWARGS = ("residual_space", "residual_gate")


class FindPathEnv(gym.Env[np.ndarray, np.ndarray]):
    """Base of :class:`~findpath_env.envs.point.FindPath2PointEnv` and
    :class:`~findpath_env.envs.arm.FindPath2ArmEnv`; see those for the documentation."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    system_name: str = ""
    #: (success tolerance, success speed) used when the constructor gets ``None``
    default_success: tuple[float, float] = (0.0, 0.0)

    def __init__(self, scenario: str | os.PathLike | Scenario | RandomScenario | MixtureScenario
                 = "random", *,
                 frame_skip: int | None = None,
                 expert_in_the_loop: bool = False, residual_scale: float = 1.0,
                 success_tolerance: float | str | None = None, success_speed: float | None = None,
                 reward: RewardConfig | dict | None = None, render_mode: str | None = None,
                 residual_space: str = "control", residual_gate: str = "always",
                 **unknown: Any):
        if unknown:  # Python's own TypeError would not say what is allowed
            raise TypeError(f"unknown keyword argument(s) {sorted(unknown)} for "
                            f"{type(self).__name__}; allowed: "
                            f"{sorted(CONSTRUCTOR_KWARGS + RESIDUAL_KWARGS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        resolved = resolve_scenario(scenario, self.system_name)
        self.random_scenario: RandomScenario | MixtureScenario | None = (
            resolved if isinstance(resolved, Distribution) else None)
        #: the fixed scenario (for a random one: its base, whose targets are resampled per episode)
        self.scenario: Scenario = resolved.base if self.random_scenario else resolved
        self.system = get_system(self.system_name)
        self.config = task_config(
            self.system_name, self.scenario, expert_in_the_loop=expert_in_the_loop,
            residual_scale=residual_scale, success_tolerance=success_tolerance,
            success_speed=success_speed, reward=reward, defaults=self.default_success,
            frame_skip=self.scenario.frame_skip if frame_skip is None else frame_skip,
            residual_space=residual_space, residual_gate=residual_gate)
        spec = self.system.spec
        self._setup(self.system.kernel_maths, n_objects=len(spec.object_names),
                    n_params=len(self.system.param_names), n_obs=spec.n_observations,
                    base_params=self.scenario.params,
                    control_bound=np.array(self.scenario.control_bound, dtype=np.float64),
                    observation_limit=spec.observation_limit, object_names=spec.object_names)

    @classmethod
    def check_scenario(cls, scenario: Any, env_kwargs: dict[str, Any] | None = None) -> None:
        """A ``ValueError`` naming the problem if ``scenario`` is not one this env class takes
        with the options ``env_kwargs``: checked up front, before a run writes anything."""
        resolve_scenario(scenario, cls.system_name)

    def _setup(self, maths, *, n_objects: int, n_params: int, n_obs: int, base_params,
               control_bound: np.ndarray, observation_limit: float,
               object_names: tuple[str, ...]) -> None:
        """What every env builds once its system, scenario and :attr:`config` are known: the
        task kernels of the system's maths, their buffers (one row), the spaces."""
        self.frame_skip = self.config.frame_skip
        self.expert_in_the_loop = self.config.expert_in_the_loop
        self.control_bound = control_bound
        self._task = get_task(maths, n_objects, n_params, n_obs)
        self._b = b = self._task.buffers(1)
        self._states, self._params, self._action = b.states, b.params, b.actions
        self._obs, self._out = b.obs, b.out
        b.bound[0] = control_bound
        b.params[0] = base_params
        self._cfg = self.config.vector()
        self._step_kernel = self._task.step_one_kernel()
        self._step_arguments = self._task.step_one_arguments(b, self._cfg)
        self._clearance_names = self._task.clearance_names
        self._violation_names = ("",) + self._task.violation_names  # index = code + 1
        self._objects = self.object_names = tuple(object_names)
        #: the task output's columns by name (:class:`~findpath_env.envs.task.OutputColumns`)
        self.output_columns: OutputColumns = self._task.columns
        c = self.output_columns
        # the info's column ranges as plain ints, read at every step (_info); distance and speed
        # are adjacent columns, copied out in one go
        assert c.speed.start == c.distance.stop
        self._info_ranges = (c.arrival.start, c.arrival.stop, c.clearance.start, c.clearance.stop,
                             c.distance.start, c.speed.stop, c.n_objects)
        self._trail: list[np.ndarray] = []
        self._window = None
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._task.n_controls,),
                                       dtype=np.float32)
        self.observation_space = spaces.Box(-observation_limit, observation_limit,
                                            shape=(n_obs,), dtype=np.float32)

    # ------------------------------------------------------------------ state
    @property
    def task(self):
        """The compiled task kernels this env steps (:class:`~findpath_env.envs.task.TaskKernels`,
        or the N-point family's): what the native vector env steps its rows with."""
        return self._task

    @property
    def state(self) -> np.ndarray:
        """The current state in the paper's order ``(x1, x2, x3, x4, y1, y2, y3, y4)`` (a copy)."""
        return self._states[0].copy()

    @property
    def params(self) -> np.ndarray:
        """The episode's parameter vector ``(P,)`` (``systems.<system>.PARAMS`` layout, a copy)."""
        return self._params[0].copy()

    @property
    def task_output(self) -> np.ndarray:
        """The task kernels' output row of the last reset/step, a read-only live view
        (columns by name: :attr:`output_columns`)."""
        view = self._out[0].view()
        view.flags.writeable = False
        return view

    @property
    def observation_buffer(self) -> np.ndarray:
        """The current observation, a read-only live view (``reset``/``step`` return copies)."""
        view = self._obs[0].view()
        view.flags.writeable = False
        return view

    @property
    def base_params(self) -> np.ndarray:
        """The fixed parameters ``(P,)`` an expert decodes observations with (the targets are
        read from the observation): the scenario's. A mixture of tiers whose fixed parameters
        differ has none (the observation does not say which tier an episode is from)."""
        hidden = getattr(self.random_scenario, "hidden_parameters", ())
        if hidden:
            raise ValueError(
                f"scenario {self.random_scenario.name!r} mixes tiers whose {', '.join(hidden)} "
                f"differ and are not in the observation: an expert that decodes observations "
                f"cannot act on it; use the env's own expert (expert_in_the_loop=True, "
                f"findpath eval --policy expert) or one of its tiers")
        return self.scenario.params

    def draw_episodes(self, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """Parameters ``(k, P)`` and initial states ``(k, n_state)`` of new episodes, one per
        generator (the vector env's resets): drawn (random scenario) or the scenario's."""
        if self.random_scenario is not None:
            return self.random_scenario.sample_each(rngs)
        k = len(rngs)
        return (np.tile(self.scenario.params, (k, 1)),
                np.tile(np.asarray(self.scenario.initial_state, dtype=np.float64), (k, 1)))

    def draw_episode(self) -> tuple[np.ndarray, np.ndarray]:
        """``(params, initial state)`` of a new episode: one draw of the random scenario with
        ``self.np_random``, or the fixed scenario's own."""
        if self.random_scenario is not None:
            params, states = self.random_scenario.sample(self.np_random, 1)
            return params[0], states[0]
        return self.scenario.params, self.scenario.initial_state

    def checked_state(self, params: np.ndarray, state, where: str) -> np.ndarray:
        """``state`` validated for an episode with ``params`` (:func:`scenario_state`)."""
        return scenario_state(self.scenario, params, state, where)

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = {} if options is None else options
        unknown = sorted(set(options) - {"state"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; allowed: ['state']")
        self._params[0], self._states[0] = self.draw_episode()
        if "state" in options:
            self._states[0] = self.checked_state(self._params[0], options["state"],
                                                 "options['state']")
        self._task.reset(np.zeros(1, dtype=np.int64), self._b, self._cfg)
        if self.render_mode is not None:
            self._trail = [self._states[0].copy()]
            if self.render_mode == "human":
                self.render()
        return self._obs[0].copy(), self._info(self._out[0].tolist())

    def step(self, action):
        a = action if type(action) is np.ndarray else np.asarray(action)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        if a.dtype.kind == "c":  # assigning would drop the imaginary part with a warning
            raise ValueError(f"action must be {shape[0]} real numbers, got dtype {a.dtype}")
        try:
            self._action[0] = a
        except (TypeError, ValueError):
            raise ValueError(f"action must be {shape[0]} numbers, got {action!r}") from None
        return self.advance()

    @property
    def action_buffer(self) -> np.ndarray:
        """The action ``(A,)`` float64 that :meth:`advance` applies, a writable live view (what
        :meth:`step` writes its validated action into)."""
        return self._action[0]

    @property
    def last_output(self) -> list[float]:
        """The task output row of the last :meth:`step` / :meth:`advance` as Python floats
        (columns by name: :attr:`output_columns`)."""
        return self._last_out

    def advance(self):
        """:meth:`step` on the action already in :attr:`action_buffer`, for a caller that wrote
        it there itself (the PettingZoo env writes its agents' actions, each validated, and
        steps through here); a non-finite action is still a ``ValueError``. Returns what
        :meth:`step` returns; :attr:`last_output` is the step's task output."""
        self._step_kernel(*self._step_arguments)
        out = self._last_out = self._out[0].tolist()
        if out[O.bad_action]:
            raise ValueError(f"action must be finite, got {self._action[0].tolist()}")
        terminated, truncated = out[O.terminated] > 0.0, out[O.truncated] > 0.0
        if self.render_mode is not None:
            self._trail.append(self._states[0].copy())
            if self.render_mode == "human":
                self.render()
        return self._obs[0].copy(), out[O.reward], terminated, truncated, self._info(out)

    def _info(self, out: list[float]) -> dict[str, Any]:
        """The info dict from one row of the task output (plain Python floats)."""
        a0, a1, c0, c1, d0, s1, k = self._info_ranges
        distance_speed = self._out[0, d0:s1].copy()
        return {
            "is_success": out[O.success] > 0.0,
            "time": out[O.time],
            "arrival_time": dict(zip(self._objects, out[a0:a1])),
            "distance": distance_speed[:k],
            "speed": distance_speed[k:],
            "clearance": dict(zip(self._clearance_names, out[c0:c1])),
            "violation": self._violation_names[int(out[O.violation]) + 1],
            "liapunov": out[O.liapunov],
            "liapunov_rate": out[O.liapunov_rate],
            "substeps": int(out[O.substeps]),
            "residual_active": out[O.gate] > 0.0,
        }

    def info_arrays(self, out: np.ndarray, violations: np.ndarray) -> dict[str, Any]:
        """The info keys as arrays ``(R, ...)`` from task output rows ``out`` (the vector env's
        info; ``violations``: the rows' violation names)."""
        c = self.output_columns
        arrival, clearance = out[:, c.arrival], out[:, c.clearance]
        return {
            "is_success": out[:, O.success] > 0.0,
            "time": out[:, O.time],
            "arrival_time": {o: arrival[:, k] for k, o in enumerate(self._objects)},
            "distance": out[:, c.distance],
            "speed": out[:, c.speed],
            "clearance": {name: clearance[:, j] for j, name in enumerate(self._clearance_names)},
            "violation": violations,
            "liapunov": out[:, O.liapunov],
            "liapunov_rate": out[:, O.liapunov_rate],
            "substeps": out[:, O.substeps].astype(np.int64),
            "residual_active": out[:, O.gate] > 0.0,
        }

    # ------------------------------------------------------------------ rendering
    def render(self):
        """``rgb_array``: an ``(H, W, 3)`` uint8 frame of targets, antitargets, the objects / arms
        and their trails (:func:`findpath_env.render.render_frame`); ``human``: that frame in a
        pygame window (if a display is available)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make()")
            return None
        trail = np.array(self._trail) if self._trail else self._states[:1].copy()
        frame = self._frame(self._params[0], trail, (480, 480))
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _frame(self, params: np.ndarray, trail: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """The RGB frame of ``trail`` (the states visited) with ``params``: the system's scene."""
        from findpath_env.render import render_frame

        return render_frame(self.system_name, params, trail, size=size)

    def _show(self, frame: np.ndarray) -> None:
        import pygame

        if self._window is None:
            try:
                pygame.display.init()
                self._window = pygame.display.set_mode(frame.shape[1::-1])
            except pygame.error as exc:
                raise RuntimeError(f"render_mode='human' needs a display ({exc}); "
                                   "use render_mode='rgb_array'") from None
            self._clock = pygame.time.Clock()
        pygame.event.pump()
        self._window.blit(pygame.surfarray.make_surface(frame.swapaxes(0, 1)), (0, 0))
        pygame.display.flip()
        self._clock.tick(self.metadata["render_fps"])

    def close(self):
        if self._window is not None:
            import pygame

            pygame.display.quit()
            pygame.quit()
            self._window = None
