r"""What ``two_point_v0``, ``two_arm_v0`` and ``n_point_v0`` share: a PettingZoo ``ParallelEnv`` with one agent per
object / robot over the centralised Gymnasium env, its AEC form, and :func:`define_module`, which
builds each module's ``raw_env``, ``env()`` and ``parallel_env()``.

**One source of truth.** The parallel env owns one centralised env
(:class:`~findpath_env.envs.base.FindPathEnv`, attribute ``centralised``) and steps it with the two
agents' actions concatenated: the scenarios, RK4 step, real-geometry safety checks, metrics,
potential and rendering are the Gymnasium env's own (:mod:`findpath_env.envs.task`). What is added
here is only the per-agent bookkeeping below.

**Agents** (``n_point_v0``: ``object_0 .. object_{N-1}``, each with its own view of the scene,
:mod:`findpath_env.pettingzoo.n_point_v0`; the rest of this docstring holds for any N with
"the other" read as "the others"). ``<prefix>_0`` is object / robot 1 of the paper (state ``x``, controls ``(u1, u2)``),
``<prefix>_1`` object / robot 2 (``y``, ``(v1, v2)``). Each acts with ``Box(-1, 1, (2,),
float32)``: its own two controls normalised by the scenario's ``control_bound``, clipped to
``[-1, 1]`` (in expert-in-the-loop mode a residual on its half of the expert, as in the Gymnasium
env). Each observes the Gymnasium observation *from its side*
(:meth:`~findpath_env.systems.System.agent_observation`): its own block first (own state and
position relative to its target), then the other's, then each relative to the other's target
(its antitarget) and the other relative to itself; identical ``Box`` spaces for both agents.
``state()`` is the centralised observation (for centralised critics).

**Rewards.** With ``d_k`` agent ``k``'s distance to its target centre and the reward weights of
:class:`~findpath_env.envs.task.RewardConfig` (``w`` = ``shaping_weight``, ``gamma``, ``bonus``,
``penalty``, ``c`` = ``control_cost``)::

    r_k   = local_ratio * l_k + (1 - local_ratio) * g
    l_k   = w (gamma phi_k(s') - phi_k(s)) + bonus [k arrives now] - c |a_k|^2 / 4     own
    phi_k = -log(1 + d_k^2 / 2)                                  own attraction (F or G of the paper)
    g     = w (gamma Phi(s') - Phi(s)) - penalty [violation]                           shared safety

``Phi = -log(1 + min(L, L_cap))`` is the Gymnasium env's potential of the *whole* Liapunov
function (its ``SHAPING`` term, :mod:`findpath_env.envs.task`), whose
barrier terms grow without bound towards every antitarget of either agent (the other's target,
base, link and disk): with the real-geometry violation penalty it is the team's safety term.
``local_ratio = 1`` makes agents selfish (own progress only), ``0`` fully cooperative (both get
``g``); the default 0.5 follows MPE's ``simple_spread``. ``k arrives`` means: within the env's
``success_tolerance`` of its target centre, slower than ``success_speed``, no violation — the
Gymnasium env's success criterion applied to one agent; the bonus is paid once.

**Terminations and truncations** (per agent):

* a violation of the real geometry (or a non-finite step) terminates every live agent; so does
  the Gymnasium env's success (both agents arrived at once);
* ``arrived_agents`` decides what an agent that arrives *first* does. It still occupies its
  target, an antitarget of the other, so it stays in the simulation either way:

  - ``"expert"`` (default): from then on it is driven by its half of the Liapunov law
    (:class:`AgentExpert`), which holds it at its target while still avoiding the other; the
    actions given for it are ignored and it gets no further reward;
  - ``"zero"``: as ``"expert"`` but with zero action (in plain mode no force: it drifts at the
    speed it arrived with, below ``success_speed``; in expert-in-the-loop mode zero residual);
  - ``"keep_acting"``: it acts and is rewarded until the whole episode ends;

* ``remove_arrived`` decides whether such an agent leaves ``agents``. ``False`` (default): it
  stays in ``agents`` (its observations go on, its rewards are 0) and terminates when the
  episode ends, so the number of agents never varies, as SuperSuit's
  ``pettingzoo_env_to_vec_env_v1`` (parameter sharing) and most MARL libraries require.
  ``True``: it terminates on arrival and PettingZoo removes it (wrap with SuperSuit's
  ``black_death_v3`` to vectorise). An episode ends when both agents have arrived, on a
  violation, or at truncation; an agent that has arrived is then ``terminated`` (it reached its
  terminal state), the others ``truncated`` at the time limit;
* every live agent is truncated after ``max_cycles`` steps (default: the Gymnasium env's
  truncation, ``t_final / dt`` RK4 steps in decisions of ``frame_skip`` RK4 steps);
* stepping with an empty action dict after every agent has left returns five empty dicts, as
  PettingZoo's own converted envs do. SuperSuit 3.11's ``black_death_v3`` relies on it: it tests
  for the episode's end with ``terminated & truncated`` (an upstream bug, fixed by SuperSuit's
  pull request 265), so it ends each episode one extra step late, with zero observations and
  rewards.

**Info** (per agent): the Gymnasium env's info (``time``, ``clearance``, ``violation``,
``liapunov``, ``liapunov_rate``; ``arrival_time`` keyed by the agent names) with ``is_success`` =
this agent has arrived and ``team_success`` = the Gymnasium env's success.

**Bad input** is a ``ValueError`` naming the agent: an action dict missing a live agent or holding
any other key, an action that is not two finite numbers. Stepping after every agent has left
with a non-empty action dict is a ``RuntimeError`` (reset first). ``env()`` has no PettingZoo bounds wrapper (``ClipOutOfBounds``
would turn a misshaped action into an ``AssertionError``): the env clips to ``[-1, 1]`` itself.
"""

from __future__ import annotations

import math
import os
import warnings
from typing import Any, Callable, Mapping

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from findpath_env.envs.base import FindPathEnv
from findpath_env.pettingzoo.expert import AgentExpert

#: what an agent that arrives before the other does (see the module docstring)
ARRIVED_RULES = ("expert", "zero", "keep_acting")
RESET_OPTIONS = ("state",)
_MISSING = object()


def parallel_metadata(name: str) -> dict[str, Any]:
    """PettingZoo metadata of one module (``name`` e.g. ``"two_point_v0"``)."""
    return {"name": name, "render_modes": ["human", "rgb_array"], "is_parallelizable": True,
            "render_fps": FindPathEnv.metadata["render_fps"]}


def own_potential(distance: float) -> float:
    """``phi_k = -log(1 + d_k^2 / 2)``: agent ``k``'s own-attraction potential."""
    return -math.log1p(0.5 * distance * distance)


class FindPathParallelEnv(ParallelEnv, EzPickle):
    """One agent per object / robot over the centralised findpath env (module docstring)."""

    metadata: dict[str, Any] = {}
    #: the centralised Gymnasium env class and the agent name prefix, set by each module
    single_env_class: type[FindPathEnv] = FindPathEnv
    agent_prefix: str = ""
    #: further keyword arguments passed on to the centralised env (``n_point_v0``: num_objects)
    centralised_kwargs: tuple[str, ...] = ()

    def __init__(self, scenario: str | os.PathLike | Any = "random", *, local_ratio: float = 0.5,
                 arrived_agents: str = "expert", remove_arrived: bool = False,
                 max_cycles: int | None = None, frame_skip: int | None = None,
                 expert_in_the_loop: bool = False, residual_scale: float = 1.0,
                 success_tolerance: float | str | None = None, success_speed: float | None = None,
                 reward: Any = None, render_mode: str | None = None, **centralised: Any):
        EzPickle.__init__(self, scenario=scenario, local_ratio=local_ratio,
                          arrived_agents=arrived_agents, remove_arrived=remove_arrived,
                          max_cycles=max_cycles, frame_skip=frame_skip,
                          expert_in_the_loop=expert_in_the_loop, residual_scale=residual_scale,
                          success_tolerance=success_tolerance, success_speed=success_speed,
                          reward=reward, render_mode=render_mode, **centralised)
        unknown = sorted(set(centralised) - set(self.centralised_kwargs))
        if unknown:
            raise TypeError(f"unknown keyword argument(s) {unknown} for {type(self).__name__}")
        if isinstance(local_ratio, bool) or not isinstance(local_ratio, (int, float)) \
                or not 0.0 <= local_ratio <= 1.0:
            raise ValueError(f"local_ratio must be a number in [0, 1], got {local_ratio!r}")
        if arrived_agents not in ARRIVED_RULES:
            raise ValueError(f"arrived_agents must be one of {list(ARRIVED_RULES)}, "
                             f"got {arrived_agents!r}")
        if not isinstance(remove_arrived, bool):
            raise ValueError(f"remove_arrived must be True or False, got {remove_arrived!r}")
        if max_cycles is not None and (isinstance(max_cycles, bool)
                                       or not isinstance(max_cycles, int) or max_cycles < 1):
            raise ValueError(f"max_cycles must be a positive integer or None, got {max_cycles!r}")
        self.centralised = self.single_env_class(
            scenario, frame_skip=frame_skip, expert_in_the_loop=expert_in_the_loop,
            residual_scale=residual_scale,
            success_tolerance=success_tolerance, success_speed=success_speed, reward=reward,
            render_mode=render_mode, **centralised)
        self.render_mode = render_mode
        self.local_ratio = float(local_ratio)
        self.arrived_agents = arrived_agents
        self.remove_arrived = remove_arrived
        #: arrived agents' actions are replaced by their hold action (all rules but keep_acting)
        self._hold_arrived = arrived_agents != "keep_acting"
        config = self.centralised.config
        #: truncation after this many steps (PettingZoo's ``parallel_api_test`` sets it); the
        #: default is the centralised env's episode: ``n_steps`` RK4 steps in decisions
        self.max_cycles = (-(-config.max_steps // config.frame_skip) if max_cycles is None
                           else max_cycles)
        #: each agent's controls: the centralised controls per object (2 in the plane, 3 in space)
        self.agent_controls = m = (self.centralised.action_space.shape[0]
                                   // len(self.centralised.object_names))
        n_agents = self.centralised.action_space.shape[0] // m
        self.possible_agents = [f"{self.agent_prefix}_{k}" for k in range(n_agents)]
        self.agents: list[str] = []
        box = self.centralised.observation_space
        # agent k's view: ``obs[order] * sign`` (None: the whole observation / no sign flips)
        self._views = self.agent_views()
        self.observation_spaces = {
            a: spaces.Box(box.low if order is None else box.low[order],
                          box.high if order is None else box.high[order], dtype=np.float32)
            for a, (order, _) in zip(self.possible_agents, self._views)}
        self.action_spaces = {a: spaces.Box(-1.0, 1.0, shape=(m,), dtype=np.float32)
                              for a in self.possible_agents}
        self.state_space = box
        r = config.reward
        self._columns = self.centralised.output_columns  # where the task output's terms are
        self._weights = (r.shaping_weight, r.gamma, r.success_bonus, r.violation_penalty)
        self._success = (config.success_tolerance, config.success_speed)
        # views of the centralised env's task buffers: the output row of the last step (reward
        # terms, distances, speeds) and the current centralised observation
        self._out = self.centralised.task_output
        self._central_obs = self.centralised.observation_buffer
        # the centralised env's action buffer: _set_actions validates and writes the agents'
        # actions there, and step() advances the env without validating them a second time
        self._action = self.centralised.action_buffer
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        self._column = {a: m * k for k, a in enumerate(self.possible_agents)}  # in the controls
        self._experts = [AgentExpert(self, a) for a in self.possible_agents]
        self._reset_episode()

    # ------------------------------------------------------------------ spaces and state
    def agent_views(self) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
        """Per agent, ``(order, sign)`` with ``obs[order] * sign`` its view of the centralised
        observation (``None``: all of it / no sign flips), from the system
        (:meth:`findpath_env.systems.System.agent_views`: two objects, agent 0 sees it as it is
        and agent 1 through the spec's ``agent_views``; N objects, agent ``k`` its own view,
        block ``k`` of :func:`findpath_env.systems.point_masses.npoint.observe_views`)."""
        central = self.centralised
        return central.system.agent_views(central.observation_space.shape[0])

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def state(self) -> np.ndarray:
        """The centralised observation of the Gymnasium env (float32, ``state_space``)."""
        return self._central_obs.copy()

    # ------------------------------------------------------------------ API
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: ``seed`` as in Gymnasium; ``options={"state": s}`` starts from the
        paper-ordered state ``s`` (validated). Other option keys are ignored with a warning
        (PettingZoo's API tests pass arbitrary ones)."""
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            warnings.warn(f"ignoring unknown reset option(s) {unknown}; allowed: {list(RESET_OPTIONS)}",
                          stacklevel=2)
        known = {k: options[k] for k in RESET_OPTIONS if k in options}
        _, info = self.centralised.reset(seed=seed, options=known)
        info["arrival_time"] = dict(zip(self.possible_agents, info["arrival_time"].values()))
        self._reset_episode()
        self.agents = self.possible_agents[:]
        observations = {a: self._observe(k) for k, a in enumerate(self.possible_agents)}
        return observations, {a: self._agent_info(info, k) for k, a in enumerate(self.agents)}

    def step(self, actions: Mapping[str, Any]):
        """One RK4 step of the centralised env with every live agent's action (``{agent: (2,)}``)
        and the arrived agents' hold actions; returns the five per-agent dicts of PettingZoo."""
        if not self.agents:
            if actions:
                raise RuntimeError("the episode is over (no live agents); call reset()")
            return {}, {}, {}, {}, {}
        self._set_actions(actions)
        obs, _, _, _, info = self.centralised.advance()
        self._steps += 1
        out = self.centralised.last_output
        cols = self._columns
        # first column of each per-object block (OutputColumns)
        dist, speed, cost = cols.distance.start, cols.speed.start, cols.cost.start
        violation = out[cols.violation] >= 0.0
        team_done = out[cols.terminated] > 0.0
        truncate = self._steps >= self.max_cycles
        w, gamma, bonus, penalty = self._weights
        tol, vmax = self._success
        lr = self.local_ratio
        shared = (1.0 - lr) * (out[cols.shaping] - (penalty if violation else 0.0))
        leave_on_arrival = self.remove_arrived and self._hold_arrived
        held_rule = self._hold_arrived
        index, arrived, phis, log1p = self._index, self._arrived, self._phi, math.log1p
        views, team_success = self._views, info["is_success"]
        info["arrival_time"] = dict(zip(self.possible_agents, info["arrival_time"].values()))
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        live = []
        for agent in self.agents:
            k = index[agent]
            d = out[dist + k]
            phi = -log1p(0.5 * d * d)  # own_potential(d), inlined: this is the hot path
            held = arrived[k] and held_rule  # arrived earlier, stays in agents: no reward
            arrives = d < tol and out[speed + k] < vmax and not (violation or arrived[k])
            own = w * (gamma * phi - phis[k]) - out[cost + k]
            if arrives:
                own += bonus
                arrived[k] = True
            phis[k] = phi
            done = team_done or (arrives and leave_on_arrival)
            order, sign = views[k]  # obs is a fresh copy: the whole of it needs no other
            observations[agent] = obs if order is None else (
                obs[order] if sign is None else obs[order] * sign)
            rewards[agent] = 0.0 if held else lr * own + shared
            if held and truncate:  # it reached its terminal state at arrival
                done = True
            terminations[agent] = done
            truncations[agent] = truncate and not done
            # _agent_info, inlined; agent 0 may keep the centralised env's dict (fresh each step)
            infos[agent] = agent_info = info.copy() if k else info
            agent_info["team_success"], agent_info["is_success"] = team_success, arrived[k]
            if not (done or truncate):
                live.append(agent)
        self.agents = live
        return observations, rewards, terminations, truncations, infos

    def render(self):
        """As the Gymnasium env: an ``(H, W, 3)`` uint8 frame (``rgb_array``) or a window."""
        return self.centralised.render()

    def close(self):
        self.centralised.close()

    # ------------------------------------------------------------------ helpers
    def _reset_episode(self) -> None:
        self._steps = 0
        n, dist = len(self.possible_agents), self._columns.distance.start
        self._arrived = [False] * n
        self._phi = [own_potential(self._out[dist + k]) for k in range(n)]

    def _observe(self, k: int) -> np.ndarray:
        """Agent ``k``'s view of the centralised observation (:meth:`agent_views`)."""
        order, sign = self._views[k]
        if order is None:
            return self._central_obs.copy()
        return self._central_obs[order] if sign is None else self._central_obs[order] * sign

    def _agent_info(self, info: dict[str, Any], k: int) -> dict[str, Any]:
        """Agent ``k``'s info: the centralised info (shallow copy; ``{**info}`` is 2x slower)
        with its own ``is_success`` and the team's as ``team_success``."""
        agent_info = info.copy()
        agent_info["team_success"] = info["is_success"]
        agent_info["is_success"] = self._arrived[k]
        return agent_info

    def _set_actions(self, actions: Mapping[str, Any]) -> None:
        """Write the live agents' actions (validated) and the arrived agents' hold actions into
        the centralised action buffer (element by element: cheaper than NumPy calls on 2-vectors)."""
        live = self.agents
        if type(actions) is not dict and not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a dict {{agent: action}} for {live}, got "
                             f"{type(actions).__name__}")
        if len(actions) != len(live):
            self._raise_for_keys(actions)
        buf = self._action
        m = self.agent_controls
        for agent in live:
            a = actions.get(agent, _MISSING)
            if a is _MISSING:
                self._raise_for_keys(actions)
            i = self._column[agent]
            try:  # a flat list of m numbers, the buffer checks the type: no NumPy call needed
                if type(a) is not np.ndarray:
                    a = np.asarray(a)
                values = a.tolist()
                if type(values) is not list or len(values) != m:
                    raise ValueError
                for j, v in enumerate(values):
                    buf[i + j] = v
            except (TypeError, ValueError):
                shape = a.shape if isinstance(a, np.ndarray) else "?"
                raise ValueError(f"action of {agent!r} must be {m} numbers, shape ({m},), got "
                                 f"shape {shape}: {a!r}") from None
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"action of {agent!r} must be finite, got {values}")
        if self._hold_arrived:
            for k, has_arrived in enumerate(self._arrived):
                if has_arrived:  # in agents or not, an arrived agent is held
                    buf[m * k:m * k + m] = self._hold_action(k)

    def _raise_for_keys(self, actions: Mapping[str, Any]) -> None:
        """The ``ValueError`` for an action dict whose keys are not the live agents."""
        live = self.agents
        missing = [a for a in live if a not in actions]
        extra = [a for a in actions if a not in live]
        problems = ([f"is missing live agent {missing[0]!r}"] if missing else []) + \
            ([f"has an entry for {extra[0]!r}, which is not a live agent"] if extra else [])
        raise ValueError(f"actions {' and '.join(problems)} (live agents: {live})")

    def _hold_action(self, k: int) -> np.ndarray:
        """The action of agent ``k`` after it has arrived and terminated (``arrived_agents``)."""
        if self.arrived_agents == "zero":
            return np.zeros(self.agent_controls)
        return self._experts[k].from_centralised(self._central_obs)


class FindPathAECEnv(parallel_to_aec_wrapper, EzPickle):
    """The AEC form (``raw_env``): PettingZoo's own parallel-to-AEC conversion of
    ``parallel_class`` (agents act in turn, the step happens when the last live one has acted)."""

    parallel_class: type[FindPathParallelEnv] = FindPathParallelEnv

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.metadata = cls.parallel_class.metadata

    def __init__(self, **kwargs):
        EzPickle.__init__(self, **kwargs)
        super().__init__(self.parallel_class(**kwargs))

    def close(self):
        self.env.close()


def define_module(name: str, single_env_class: type[FindPathEnv], agent_prefix: str,
                  module: str, doc: str, centralised_kwargs: tuple[str, ...] = ()) -> tuple[type[FindPathParallelEnv], type[FindPathAECEnv],
                                                  Callable[..., AECEnv],
                                                  Callable[..., FindPathParallelEnv]]:
    """What one PettingZoo module defines, built for the module ``module`` (its ``__name__``, so
    that the classes pickle by reference): the parallel env class (named ``TwoPointParallelEnv``
    for ``two_point_v0``), ``raw_env`` (the AEC class), ``env(**kwargs)`` (AEC, wrapped as
    PettingZoo does: order enforcing) and ``parallel_env(**kwargs)`` (the native parallel env).
    No bounds wrapper: the env clips actions to ``[-1, 1]`` itself and rejects non-finite ones."""
    class_name = "".join(part.capitalize() for part in name.split("_")[:-1]) + "ParallelEnv"
    parallel_class = type(class_name, (FindPathParallelEnv,), {
        "__doc__": doc, "__module__": module, "__qualname__": class_name,
        "metadata": parallel_metadata(name), "single_env_class": single_env_class,
        "agent_prefix": agent_prefix, "centralised_kwargs": tuple(centralised_kwargs)})
    raw_env = type("raw_env", (FindPathAECEnv,), {
        "__doc__": f"The AEC ``{name}`` env without wrappers.", "__module__": module,
        "__qualname__": "raw_env", "parallel_class": parallel_class})

    def env(**kwargs) -> AECEnv:
        return OrderEnforcingWrapper(raw_env(**kwargs))

    def parallel_env(**kwargs) -> FindPathParallelEnv:
        return parallel_class(**kwargs)

    env.__doc__ = f"The AEC ``{name}`` env (``raw_env`` with order enforcing); see the module docs."
    parallel_env.__doc__ = f"The native parallel ``{name}`` env; see the module docs."
    env.__module__ = parallel_env.__module__ = module
    return parallel_class, raw_env, env, parallel_env
