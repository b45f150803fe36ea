r"""The task, written once: observation, reward, termination and info of both systems, batched over
a leading axis and compiled with numba from the core maths (:mod:`findpath_env.systems`,
:mod:`findpath_env.integrate`, :mod:`findpath_env.geometry`).

The single envs (:mod:`~findpath_env.envs.point`, :mod:`~findpath_env.envs.arm`), the native
vector env (:mod:`~findpath_env.envs.vector`) and the PettingZoo envs all call the two kernels of
:class:`TaskKernels` on ``(N, ...)`` arrays (``N = 1`` for a single env, serial; a batch runs in
parallel), so one transition is computed by exactly the same code everywhere.

**One step** of row ``i`` (``step``) is one *decision*: the action is held for ``frame_skip``
RK4 steps (the decision interval ``frame_skip * dt``), and after every one of them:

1. the action ``a`` (4 numbers) must be finite, else the row is flagged ``BAD_ACTION`` and left
   untouched (checked once, before the first RK4 step); it is clipped to ``[-1, 1]`` and scaled
   by the scenario's ``control_bound`` ``B``;
2. one RK4 step (:mod:`findpath_env.integrate`): plain mode holds ``u = B a`` over the step
   (zero-order hold); expert-in-the-loop mode applies ``clip(expert(s) + residual_scale B a,
   -B, B)`` in every RK4 stage (only the residual is held; the expert is recomputed in every
   stage, as the paper integrates). A non-finite result keeps the last state and is a
   ``non_finite`` violation;
3. clearances: the real geometry's (:mod:`findpath_env.geometry`) and, for the point masses, the
   arena's ``out_of_bounds`` (the spec's ``task_clearance_names``); the first negative one (in
   that order) is the violation;
4. success: both objects within ``success_tolerance`` of their target centres, each moving slower
   than ``success_speed`` (point: ``|velocity|``; arm: gripper speed ``sqrt((x3 x2)^2 + x4^2)``),
   and no violation;
5. ``arrival_time`` of each object: the first time within the scenario's ``arrival_tolerance``
   (the paper's criterion, docs/corrections.md#arrival-tolerance), ``inf`` until then (a
   first-passage time that has not happened; unlike NaN it compares equal to itself, which
   Gymnasium's determinism checks need);
6. the RK4 step's reward (below) is added to the decision's; ``terminated = success or
   violation``; ``truncated`` when the step count reaches the scenario's ``n_steps``
   (``t = t_final``) without termination. Either ends the decision interval there: the
   ``SUBSTEPS`` column (``info["substeps"]``) says how many RK4 steps ran.

**Reward** (all weights in :class:`RewardConfig`), summed over the RK4 steps of a decision::

    r = w (gamma Phi(s') - Phi(s)) + bonus [success] - penalty [violation] - c |a|^2 / 4
    Phi(s) = -log(1 + min(L(s), L_cap) / L_0),   Phi = -log(1 + L_cap / L_0) outside the
                                                 Liapunov domain and at a violation

(``L_0 = liapunov_scale``, default 1). ``potential="distance"`` replaces the Liapunov function by
the objects' distances to their own targets, ``Phi = -sum_k log(1 + min(d_k^2 / (2 l^2), L_cap))``
(``l = distance_scale``, floor ``-2 log(1 + L_cap)``): an ablation that keeps the attraction and
drops the antitarget barriers from the shaping, leaving avoidance to the violation penalty
(measured on the arms: README, "RL baselines").

*Why it cannot be gamed.* With the default ``gamma = 1`` the shaping terms of an episode
telescope: whatever the horizon, truncation or termination, their sum is ``Phi(s_T) - Phi(s_0)``,
and the return is that plus the bonus, minus the penalty and the control cost. Standing still
earns 0, fleeing or dithering earns ``Phi(s_T) - Phi(s_0) <= 0`` (L grows away from the targets)
minus the control cost, a violation ends at the floor ``-log(1 + L_cap)`` (so it loses at least
``log(1 + L_cap) - log(1 + L(s_0))`` plus the penalty, less than idling from any state), and only
reaching the targets (``Phi`` near 0, its maximum) collects the bonus. The policy-invariance of
potential shaping (Ng, Harada & Russell 1999) needs the shaping discount to equal the agent's
only in the infinite-horizon discounted setting; on a truncated episode with a negative
potential, ``gamma < 1`` pays ``(1 - gamma) log(1 + L)`` per step for staying far from the
targets (measured: hovering out-earned the expert), so the default does not follow the agent's
discount. The agent may still discount: its discounted sum of ``Phi(s_{t+1}) - Phi(s_t)`` is
``-Phi(s_0) + (1 - g) sum_t g^(t-1) Phi(s_t) + ...``, which, with ``Phi <= 0``, prefers getting to
low L sooner. *Terminal and truncated states:* the potential of the last state is the state's
own (about 0 at a success), the floor at a violation; nothing is added at truncation (agents
bootstrap from the truncated state's value). ``RewardConfig.gamma < 1`` is kept for experiments
with Ng's discounted form, with the caveat above.

L spans orders of magnitude (about 1.5e3 at the start of Example 1, 1e-5 at the end of Example 3,
unbounded near antitargets), so the raw ``-L`` would drown every other term and blow up near the
barriers; ``-log(1 + L)`` is monotone in L (the same ordering of states, so still a potential that
points downhill along the expert's flow) and bounded by the cap. Outside the domain (a state
inside a Liapunov antitarget, reachable in plain mode where the real geometry is still clear) L is
meaningless and Phi takes its floor value. ``c |a|^2 / 4`` is the mean square of the *normalised*
action per RK4 step (in expert-in-the-loop mode: of the residual, so the pure expert pays none).

**Per system**, everything here comes from the system's spec
(:class:`findpath_env.systems.SystemSpec`): the observation, speeds, the task's clearances and the
swept collision check are its jitable functions, the observation limit, object names and agent
views its data; the kernels are compiled once per registered fixed-layout system.

**Per-agent use** (PettingZoo): :data:`AGENT_VIEWS` reorders an observation so that agent ``k``'s
own block comes first (:func:`agent_observation`); the step output carries the shared shaping
term and each agent's own control cost (``COST_1``, ``COST_2``), so team and individual rewards
can be composed without recomputing anything.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from types import SimpleNamespace

import numpy as np
from numba import get_num_threads, njit, prange
from numba.extending import register_jitable

from findpath_env import integrate
from findpath_env._numba import MATHS_STAMP, borrowed
from findpath_env.scenario import arrived, check_frame_skip
from findpath_env.systems import SYSTEMS, SystemSpec, get_system, spec

# ---------------------------------------------------------------------------- layouts
#: columns of the per-row step output ``out`` (N, OUT_BASE + n_clearances)
REWARD, SHAPING, COST_1, COST_2, TERMINATED, TRUNCATED, SUCCESS, VIOLATION, TIME, LIAPUNOV, \
    LIAPUNOV_RATE, DIST_1, DIST_2, SPEED_1, SPEED_2, ARRIVAL_1, ARRIVAL_2, BAD_ACTION, \
    SUBSTEPS, CONTROL_1, CONTROL_2, CONTROL_3, CONTROL_4 = range(23)
OUT_BASE = 23
#: ``out[:, TARGET_DISTANCES]`` (N, 2): each object's distance to its own target centre after the
#: step; ``out[:, CONTROL]`` (N, 4): the control applied at the start of the step's decision
#: interval in action units (``u / control_bound``; plain mode: the held, clipped action; expert in
#: the loop: the first RK4 stage's ``clip(expert(s) + residual_scale B a, -B, B) / B``), 0 at a reset
TARGET_DISTANCES = slice(DIST_1, DIST_2 + 1)
CONTROL = slice(CONTROL_1, CONTROL_4 + 1)
#: columns of the per-row memory (N, MEMORY): step count, arrival times, current potential
M_STEP, M_ARRIVAL_1, M_ARRIVAL_2, M_PHI = range(4)
MEMORY = 4
#: entries of the config vector built by :meth:`TaskConfig.vector`
(C_DT, C_EXPERT_WEIGHT, C_RESIDUAL_SCALE, C_SUCCESS_TOL, C_SUCCESS_SPEED, C_ARRIVAL_TOL,
 C_RADIUS, C_SHAPING_WEIGHT, C_GAMMA, C_LIAPUNOV_CAP, C_SUCCESS_BONUS, C_VIOLATION_PENALTY,
 C_CONTROL_COST, C_MAX_STEPS, C_OBS_LIMIT, C_FRAME_SKIP, C_ARENA_RADIUS, C_LIAPUNOV_SCALE,
 C_POTENTIAL, C_DISTANCE_SCALE, C_RESIDUAL_SPACE) = range(21)
N_CONFIG = 21
#: the shaping potentials (``RewardConfig.potential``), coded as ``C_POTENTIAL``
POTENTIALS = ("liapunov", "distance")
#: where the residual enters the expert in the loop (``TaskConfig.residual_space``), coded as
#: ``C_RESIDUAL_SPACE``: added to the law's control (``residual_scale * B * a``), or to the
#: accelerations the law demands (``residual_scale * a``, the systems' ``steered_control``)
RESIDUAL_SPACES = ("control", "acceleration")

def _agent_views(system_spec: SystemSpec) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    views = []
    for order, negated in system_spec.agent_views:
        sign = np.ones(len(order), dtype=np.float32)
        sign[list(negated)] = -1.0
        views.append((np.array(order), sign))
    return tuple(views)


#: per fixed-layout system, agent k's view ``(order, sign)`` (k >= 1; agent 0: identity):
#: ``obs[..., order] * sign`` puts its own block first (the spec's ``agent_views``)
AGENT_VIEWS: dict[str, tuple[tuple[np.ndarray, np.ndarray], ...]] = {
    name: _agent_views(s.spec) for name, s in SYSTEMS.items()}


def agent_observation(system: str, obs: np.ndarray, agent: int) -> np.ndarray:
    """``obs`` ``(..., n_obs)`` as seen by agent ``agent`` (0 or 1): its own object first."""
    if agent == 0:
        return obs
    order, sign = AGENT_VIEWS[system][agent - 1]
    return obs[..., order] * sign


# ---------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward (see the module docstring for the formula)."""

    shaping_weight: float = 1.0
    gamma: float = 1.0
    liapunov_cap: float = 1.0e6
    liapunov_scale: float = 1.0
    potential: str = "liapunov"
    distance_scale: float = 0.05
    success_bonus: float = 10.0
    violation_penalty: float = 10.0
    control_cost: float = 0.01

    @classmethod
    def from_kwargs(cls, reward: "RewardConfig | dict | None") -> "RewardConfig":
        """A config from ``None`` (defaults), a mapping of field overrides or a config."""
        if reward is None:
            return cls()
        if isinstance(reward, cls):
            return reward
        if not isinstance(reward, dict):
            raise ValueError(f"reward must be a dict or RewardConfig, got {type(reward).__name__}")
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(set(reward) - allowed)
        if unknown:
            raise ValueError(f"unknown reward key(s) {unknown}; allowed: {sorted(allowed)}")
        out = cls(**{**asdict(cls()), **reward})
        if out.potential not in POTENTIALS:
            raise ValueError(f"reward.potential must be one of {list(POTENTIALS)}, got {out.potential!r}")
        for f in fields(cls):
            if f.name == "potential":
                continue
            v = getattr(out, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"reward.{f.name} must be a finite number >= 0, got {v!r}")
        if (not 0 <= out.gamma <= 1 or not out.liapunov_cap > 0 or not out.liapunov_scale > 0
                or not out.distance_scale > 0):
            raise ValueError(f"reward.gamma must be in [0, 1], reward.liapunov_cap > 0, "
                             f"reward.liapunov_scale > 0 and reward.distance_scale > 0, got "
                             f"{out.gamma}, {out.liapunov_cap}, {out.liapunov_scale} and "
                             f"{out.distance_scale}")
        return out


@dataclass(frozen=True)
class TaskConfig:
    """Everything the kernels need besides states and parameters, validated."""

    system: str
    dt: float
    max_steps: int
    arrival_tolerance: float
    safety_radius: float
    success_tolerance: float
    success_speed: float
    expert_in_the_loop: bool = False
    residual_scale: float = 1.0
    reward: RewardConfig = RewardConfig()
    frame_skip: int = 1
    arena_radius: float = math.inf
    residual_space: str = "control"

    def __post_init__(self):
        for name in ("success_tolerance", "success_speed", "residual_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        object.__setattr__(self, "frame_skip", check_frame_skip(self.frame_skip, self.max_steps))
        if not self.arena_radius > 0:
            raise ValueError(f"arena_radius must be > 0, got {self.arena_radius!r}")
        if self.residual_space not in RESIDUAL_SPACES:
            raise ValueError(f"residual_space must be one of {list(RESIDUAL_SPACES)}, got "
                             f"{self.residual_space!r}")

    def vector(self) -> np.ndarray:
        """The float64 config vector indexed by the ``C_*`` constants."""
        r = self.reward
        v = np.empty(N_CONFIG)
        v[C_DT], v[C_MAX_STEPS] = self.dt, self.max_steps
        v[C_EXPERT_WEIGHT] = 1.0 if self.expert_in_the_loop else 0.0
        v[C_RESIDUAL_SCALE] = self.residual_scale if self.expert_in_the_loop else 1.0
        v[C_SUCCESS_TOL], v[C_SUCCESS_SPEED] = self.success_tolerance, self.success_speed
        v[C_ARRIVAL_TOL], v[C_RADIUS] = self.arrival_tolerance, self.safety_radius
        v[C_SHAPING_WEIGHT], v[C_GAMMA], v[C_LIAPUNOV_CAP] = r.shaping_weight, r.gamma, r.liapunov_cap
        v[C_SUCCESS_BONUS], v[C_VIOLATION_PENALTY] = r.success_bonus, r.violation_penalty
        v[C_CONTROL_COST] = r.control_cost
        v[C_OBS_LIMIT] = spec(self.system).observation_limit
        v[C_FRAME_SKIP], v[C_ARENA_RADIUS] = self.frame_skip, self.arena_radius
        v[C_LIAPUNOV_SCALE] = r.liapunov_scale
        v[C_POTENTIAL], v[C_DISTANCE_SCALE] = POTENTIALS.index(r.potential), r.distance_scale
        # steering needs the expert in the loop; the plain mode's action is the control itself
        v[C_RESIDUAL_SPACE] = RESIDUAL_SPACES.index(self.residual_space) if self.expert_in_the_loop else 0
        return v


def violation_names(system: str) -> tuple[str, ...]:
    """Violation names by code (``out[:, VIOLATION]``): the task's clearances (the spec's
    ``task_clearance_names``: the real geometry's and, for the point masses, the arena's
    ``out_of_bounds``), then ``non_finite``."""
    return spec(system).task_clearance_names + ("non_finite",)


def decode_observation(system: str, obs: np.ndarray, base_params: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Paper-ordered states ``(..., 8)`` and parameters ``(..., P)`` that reproduce ``obs``
    ``(..., n_obs)`` given the fixed parameters ``base_params`` ``(P,)`` (targets overwritten).

    Points are translation invariant, so the frame is chosen with ``p1`` at the origin; arms are
    decoded in the world frame from their (fixed) bases. Used by the expert policy."""
    o = np.asarray(obs, dtype=np.float64)
    params = np.broadcast_to(np.asarray(base_params, dtype=np.float64),
                             o.shape[:-1] + (len(base_params),)).copy()
    s = get_system(system).spec.decode_observation(o, params)
    return s, params


def expert_actions(system: str, central_obs: np.ndarray, base_params: np.ndarray,
                   control_bound: np.ndarray) -> np.ndarray:
    """Normalised centralised expert actions ``(..., 4)`` float32 from centralised observations
    ``(..., n_obs)``: ``clip(u / control_bound, -1, 1)``, a non-finite control (only on an
    antitarget's boundary) pushed to the bound. ``agents.expert.LiapunovExpert`` and the
    PettingZoo per-agent experts both act through this function; ``system="npoint"`` (N point
    masses, ``(..., 2N)``) is :func:`findpath_env.envs.task_npoint.expert_actions`."""
    if spec(system).variable_objects:  # imported here: task_npoint builds on this module
        from findpath_env.envs.task_npoint import expert_actions as npoint_expert_actions
        return npoint_expert_actions(central_obs, base_params, control_bound)
    states, params = decode_observation(system, np.asarray(central_obs, dtype=np.float64), base_params)
    with np.errstate(all="ignore"):
        u = get_system(system).expert_control(states, params) / control_bound
    return np.clip(np.nan_to_num(u, nan=0.0, posinf=1.0, neginf=-1.0), -1.0, 1.0).astype(np.float32)



# ---------------------------------------------------------------------------- reward pieces
# written once for every task kernel (these two systems' and the N point masses' of
# :mod:`findpath_env.envs.task_npoint`), in the summation order the two-object kernels always had
@register_jitable
def potential_floor(cfg):
    """The lowest value of the configured potential: where a violation ends an episode."""
    if cfg[C_POTENTIAL] == 0.0:
        return -np.log1p(cfg[C_LIAPUNOV_CAP] / cfg[C_LIAPUNOV_SCALE])
    return -2.0 * np.log1p(cfg[C_LIAPUNOV_CAP])


@register_jitable
def distance_potential(d, cfg):
    """``-sum_k log(1 + min(d_k^2 / (2 l^2), cap))`` over the objects' distances ``d`` to their
    targets, ``l = distance_scale`` (summed in object order from 0)."""
    cap = cfg[C_LIAPUNOV_CAP]
    k = 0.5 / (cfg[C_DISTANCE_SCALE] * cfg[C_DISTANCE_SCALE])
    total = 0.0
    for j in range(len(d)):
        total = total + np.log1p(min(k * d[j] * d[j], cap))
    return -total


@register_jitable
def liapunov_potential(b, L, cfg):
    """``-log(1 + min(L, cap) / scale)``; the floor outside the domain (some barrier ``b_j <= 0``)
    or where ``L`` reaches the cap (also NaN)."""
    for j in range(len(b)):
        if not b[j] > 0.0:
            return potential_floor(cfg)
    if not L < cfg[C_LIAPUNOV_CAP]:  # also catches NaN
        return potential_floor(cfg)
    return -np.log1p(L / cfg[C_LIAPUNOV_SCALE])


@register_jitable
def shaping_term(phi, phi_before, cfg):
    """``w (gamma Phi(s') - Phi(s))``."""
    return cfg[C_SHAPING_WEIGHT] * (cfg[C_GAMMA] * phi - phi_before)


@register_jitable
def add_substep_reward(reward, shaping, costs, success, violated, cfg):
    """``reward`` plus one RK4 step's ``shaping - sum_k costs_k`` (each object's control cost,
    subtracted in object order), ``+ bonus`` at a success, ``- penalty`` at a violation."""
    x = shaping
    for j in range(len(costs)):
        x = x - costs[j]
    reward = reward + x
    if success:
        reward += cfg[C_SUCCESS_BONUS]
    if violated:
        reward -= cfg[C_VIOLATION_PENALTY]
    return reward


# ---------------------------------------------------------------------------- kernels
def _compile(system_spec: SystemSpec) -> SimpleNamespace:
    name, mod = system_spec.name, system_spec.maths
    observation, speeds = system_spec.observation, system_spec.speeds
    swept_collision, clearances = system_spec.swept_collision, system_spec.task_clearances
    rk4, stage_control = integrate.kernels(name).rk4, integrate.kernels(name).stage_control
    dynamics, gradient = mod.dynamics, mod.gradient
    liapunov, barriers, target_distance = mod.liapunov, mod.barriers, mod.target_distance

    @integrate.jitable_as(name)
    def potential(s, p, L, cfg):
        """The configured potential at ``s`` (:func:`distance_potential` or
        :func:`liapunov_potential`; ``L = liapunov(s, p)``)."""
        if cfg[C_POTENTIAL] != 0.0:
            return distance_potential(target_distance(s, p), cfg)
        return liapunov_potential(barriers(s, p), L, cfg)

    @integrate.jitable_as(name)
    def describe(i, s, p, u, cfg, memory, obs, out):
        """Observation and the state-dependent columns of ``out`` for row ``i`` at state ``s``;
        returns the violation code (-1: none) and ``L(s)``. dL/dt is taken under ``u``, the
        control the RK4 stages' rule ``clip(w expert(s) + r, -b, b)`` gives at ``s``."""
        o = observation(s, p)
        lim = cfg[C_OBS_LIMIT]
        for j in range(len(o)):
            obs[i, j] = min(max(o[j], -lim), lim)
        g = gradient(s, p)
        f = dynamics(s, u, p)
        rate = 0.0
        for j in range(8):
            rate += g[j] * f[j]
        L = liapunov(s, p)
        out[i, LIAPUNOV] = L if np.isfinite(L) else cfg[C_LIAPUNOV_CAP]
        out[i, LIAPUNOV_RATE] = rate if np.isfinite(rate) else 0.0
        d = target_distance(s, p)
        v = speeds(s)
        out[i, DIST_1], out[i, DIST_2] = d[0], d[1]
        out[i, SPEED_1], out[i, SPEED_2] = v[0], v[1]
        t = memory[i, M_STEP] * cfg[C_DT]
        out[i, TIME] = t
        tol = cfg[C_ARRIVAL_TOL]
        if memory[i, M_ARRIVAL_1] == np.inf and arrived(d[0], tol):
            memory[i, M_ARRIVAL_1] = t
        if memory[i, M_ARRIVAL_2] == np.inf and arrived(d[1], tol):
            memory[i, M_ARRIVAL_2] = t
        out[i, ARRIVAL_1], out[i, ARRIVAL_2] = memory[i, M_ARRIVAL_1], memory[i, M_ARRIVAL_2]
        c = clearances(s, p, cfg[C_RADIUS], cfg[C_ARENA_RADIUS])
        code = -1
        for j in range(len(c)):
            out[i, OUT_BASE + j] = c[j]
            if code < 0 and c[j] < 0.0:
                code = j
        return code, L

    @integrate.jitable_as(name)
    def reset_row(i, states, params, bound, cfg, memory, obs, out):
        s = (states[i, 0], states[i, 1], states[i, 2], states[i, 3],
             states[i, 4], states[i, 5], states[i, 6], states[i, 7])
        p = params[i]
        memory[i, M_STEP] = 0.0
        memory[i, M_ARRIVAL_1] = np.inf
        memory[i, M_ARRIVAL_2] = np.inf
        b = bound[i]
        u = stage_control(s, p, (0.0, 0.0, 0.0, 0.0), cfg[C_EXPERT_WEIGHT],
                          (-b[0], -b[1], -b[2], -b[3]), (b[0], b[1], b[2], b[3]),
                          cfg[C_RESIDUAL_SPACE])
        code, L = describe(i, s, p, u, cfg, memory, obs, out)
        memory[i, M_PHI] = potential(s, p, L, cfg)
        for j in range(VIOLATION):  # reward .. success: nothing happened yet
            out[i, j] = 0.0
        out[i, VIOLATION] = -1.0
        out[i, BAD_ACTION] = 0.0
        out[i, SUBSTEPS] = 0.0
        for j in range(CONTROL_1, CONTROL_4 + 1):  # no control applied yet
            out[i, j] = 0.0

    @integrate.jitable_as(name)
    def step_row(i, states, params, actions, bound, cfg, memory, obs, out):
        # borrowed: the row views and the calls below skip reference counting (findpath_env._numba)
        states, params, actions, bound = borrowed(states), borrowed(params), borrowed(actions), borrowed(bound)
        cfg, memory, obs, out = borrowed(cfg), borrowed(memory), borrowed(obs), borrowed(out)
        a = actions[i]
        if not (np.isfinite(a[0]) and np.isfinite(a[1]) and np.isfinite(a[2]) and np.isfinite(a[3])):
            out[i, BAD_ACTION] = 1.0
            return
        out[i, BAD_ACTION] = 0.0
        a0 = min(max(a[0], -1.0), 1.0)
        a1 = min(max(a[1], -1.0), 1.0)
        a2 = min(max(a[2], -1.0), 1.0)
        a3 = min(max(a[3], -1.0), 1.0)
        b = bound[i]
        k = cfg[C_RESIDUAL_SCALE]
        steer = cfg[C_RESIDUAL_SPACE]
        if steer != 0.0:  # accelerations added inside the law, not controls after it
            r = (k * a0, k * a1, k * a2, k * a3)
        else:
            r = (k * a0 * b[0], k * a1 * b[1], k * a2 * b[2], k * a3 * b[3])
        p = params[i]
        w, lo, hi = cfg[C_EXPERT_WEIGHT], (-b[0], -b[1], -b[2], -b[3]), (b[0], b[1], b[2], b[3])
        c = 0.25 * cfg[C_CONTROL_COST]
        cost1 = c * (a0 * a0 + a1 * a1)  # per RK4 step: the held action costs k times over k steps
        cost2 = c * (a2 * a2 + a3 * a3)
        floor = potential_floor(cfg)
        tol, vmax = cfg[C_SUCCESS_TOL], cfg[C_SUCCESS_SPEED]
        reward = shaping_sum = 0.0
        success = terminated = truncated = False
        code = -1
        n_sub = 0
        # the decision interval: the action (plain mode) or the residual (expert in the loop, the
        # expert still recomputed in every RK4 stage) is held for frame_skip RK4 steps; safety and
        # success are checked after every one, and the first that ends the episode ends the loop
        for _ in range(int(cfg[C_FRAME_SKIP])):
            s = (states[i, 0], states[i, 1], states[i, 2], states[i, 3],
                 states[i, 4], states[i, 5], states[i, 6], states[i, 7])
            new, u = rk4(s, p, r, w, lo, hi, cfg[C_DT], steer)
            if n_sub == 0:  # the control at the decision's start, in action units
                if w != 0.0:
                    out[i, CONTROL_1], out[i, CONTROL_2] = u[0] / b[0], u[1] / b[1]
                    out[i, CONTROL_3], out[i, CONTROL_4] = u[2] / b[2], u[3] / b[3]
                else:  # the held action itself (u / B would round it)
                    out[i, CONTROL_1], out[i, CONTROL_2] = k * a0, k * a1
                    out[i, CONTROL_3], out[i, CONTROL_4] = k * a2, k * a3
            s_old = s
            finite = True
            for j in range(8):
                finite = finite and np.isfinite(new[j])
            if finite:
                s = new
                for j in range(8):
                    states[i, j] = new[j]
            memory[i, M_STEP] += 1.0
            n_sub += 1
            if w != 0.0:  # the control rule at the new state (held controls stay as they are)
                u = stage_control(s, p, r, w, lo, hi, steer)
            code, L = describe(i, s, p, u, cfg, memory, obs, out)
            swept = swept_collision(s_old, s, cfg[C_RADIUS])
            if swept < out[i, OUT_BASE]:
                out[i, OUT_BASE] = swept
                if swept < 0.0:
                    code = 0
            if not finite:
                code = len(out[i]) - OUT_BASE  # "non_finite", after the clearances
            # a violation ends the episode at the potential's floor: whatever state it ends in,
            # a violation can never be worth more than staying put (see the module docstring)
            phi = floor if code >= 0 else potential(s, p, L, cfg)
            shaping = shaping_term(phi, memory[i, M_PHI], cfg)
            memory[i, M_PHI] = phi
            shaping_sum += shaping
            success = (code < 0 and out[i, DIST_1] < tol and out[i, DIST_2] < tol
                       and out[i, SPEED_1] < vmax and out[i, SPEED_2] < vmax)
            reward = add_substep_reward(reward, shaping, (cost1, cost2), success, code >= 0, cfg)
            terminated = success or code >= 0
            truncated = not terminated and memory[i, M_STEP] >= cfg[C_MAX_STEPS]
            if terminated or truncated:
                break
        out[i, REWARD], out[i, SHAPING] = reward, shaping_sum
        out[i, COST_1], out[i, COST_2] = n_sub * cost1, n_sub * cost2
        out[i, TERMINATED] = 1.0 if terminated else 0.0
        out[i, TRUNCATED] = 1.0 if truncated else 0.0
        out[i, SUCCESS] = 1.0 if success else 0.0
        out[i, VIOLATION] = code
        out[i, SUBSTEPS] = n_sub

    # error_model="numpy": a division by zero near an antitarget gives inf/NaN (caught by the
    # non-finite guards above) instead of raising ZeroDivisionError
    # numba's on-disk cache keys a closure by its qualname and the pickled closure cells; the
    # local helpers pickle by name (the same for both systems), so every kernel also closes over
    # the system name, which keeps the point and arm kernels apart in the cache, and the maths'
    # source stamp, which recompiles them when the maths change (findpath_env._numba)
    tag = f"{name}_{MATHS_STAMP}"

    @njit(cache=True, error_model="numpy")
    def step_one(states, params, actions, bound, cfg, memory, obs, out):
        if len(tag) == 0:
            return
        step_row(0, states, params, actions, bound, cfg, memory, obs, out)

    @njit(cache=True, parallel=True, error_model="numpy")
    def step_batch(states, params, actions, bound, cfg, memory, obs, out, active):
        if len(tag) == 0:
            return
        for i in prange(states.shape[0]):
            if active[i]:
                step_row(i, states, params, actions, bound, cfg, memory, obs, out)

    @njit(cache=True, error_model="numpy")
    def step_rows(states, params, actions, bound, cfg, memory, obs, out, active):
        """``step_batch`` on the calling thread: with one numba thread the parallel kernel only
        adds its launch and a longer first compile (measured: most of a fresh install's first
        ``findpath eval``)."""
        if len(tag) == 0:
            return
        for i in range(states.shape[0]):
            if active[i]:
                step_row(i, states, params, actions, bound, cfg, memory, obs, out)

    @njit(cache=True, error_model="numpy")
    def reset_rows(rows, states, params, bound, cfg, memory, obs, out):
        if len(tag) == 0:
            return
        for i in rows:
            reset_row(i, states, params, bound, cfg, memory, obs, out)

    return SimpleNamespace(step_one=step_one, step_batch=step_batch, step_rows=step_rows,
                           reset_rows=reset_rows)


class TaskKernels:
    """The compiled task of one system and the buffers' shapes.

    Buffers (all C-contiguous, rows = environments): ``states`` (N, 8) float64, ``params``
    (N, P) float64, ``actions`` (N, 4) float64, ``bound`` (N, 4) float64, ``cfg`` from
    :meth:`TaskConfig.vector`, ``memory`` (N, MEMORY) float64, ``obs`` (N, n_obs) float32,
    ``out`` (N, OUT_BASE + n_clearances) float64.

    * ``step_one(...)`` steps row 0 serially (the single env's hot path);
    * ``step_batch(..., active)`` steps the rows where ``active`` (N,) bool is true, in parallel;
    * ``step_rows(..., active)`` does the same serially (bit for bit: rows are independent);
    * :meth:`batch_stepper` is the one of the two to use with the current numba thread count;
    * ``reset_rows(rows, ...)`` (int64 indices) starts new episodes at the rows' current states.
    """

    def __init__(self, system: str):
        self.system = get_system(system).name
        self.spec = get_system(system).spec
        self.n_obs = self.spec.n_observations
        self.clearance_names = self.spec.task_clearance_names
        self.violation_names = violation_names(self.system)
        self.n_out = OUT_BASE + len(self.clearance_names)
        k = _KERNELS[self.system]
        self.step_one, self.step_batch, self.reset_rows = k.step_one, k.step_batch, k.reset_rows
        self.step_rows = k.step_rows

    def batch_stepper(self):
        """``step_batch`` with more than one numba thread, else ``step_rows`` (a serial kernel
        compiles faster and skips the thread launch)."""
        return self.step_batch if get_num_threads() > 1 else self.step_rows

    def buffers(self, n: int, n_params: int) -> SimpleNamespace:
        """Fresh zeroed buffers for ``n`` rows."""
        return SimpleNamespace(
            states=np.zeros((n, 8)), params=np.zeros((n, n_params)), actions=np.zeros((n, 4)),
            bound=np.zeros((n, 4)), memory=np.zeros((n, MEMORY)),
            obs=np.zeros((n, self.n_obs), dtype=np.float32), out=np.zeros((n, self.n_out)),
        )


_KERNELS = {name: _compile(s.spec) for name, s in SYSTEMS.items()}
_TASKS: dict[str, TaskKernels] = {}


def get_task(system: str) -> TaskKernels:
    """The (shared) :class:`TaskKernels` of a system."""
    if system not in _TASKS:
        _TASKS[system] = TaskKernels(system)
    return _TASKS[system]
