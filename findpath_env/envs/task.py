r"""The task, written once for every system and any number of objects: observation, reward,
termination and info, batched over a leading axis and compiled with numba from a system's maths
(:class:`~findpath_env.systems.base.KernelMaths`) and the one RK4 (:mod:`findpath_env.integrate`).

Every single env, the native vector env (:mod:`~findpath_env.envs.vector`) and the PettingZoo
envs call the kernels of :class:`TaskKernels` on ``(N, ...)`` buffers (``N = 1`` for a single env,
serial; a batch runs in parallel), so one transition is computed by exactly the same code
everywhere, for every system.

**One step** of row ``i`` (``step``) is one *decision*: the action is held for ``frame_skip``
RK4 steps (the decision interval ``frame_skip * dt``), and after every one of them:

1. the action ``a`` (one number per control) must be finite, else the row is flagged ``BAD_ACTION`` and left
   untouched (checked once, before the first RK4 step); it is clipped to ``[-1, 1]`` and scaled
   by the scenario's ``control_bound`` ``B``;
2. one RK4 step (:mod:`findpath_env.integrate`): plain mode holds ``u = B a`` over the step
   (zero-order hold); expert-in-the-loop mode applies ``clip(expert(s) + residual_scale B a,
   -B, B)`` in every RK4 stage (only the residual is held; the expert is recomputed in every
   stage, as the paper integrates). A non-finite result keeps the last state and is a
   ``non_finite`` violation;
3. clearances (the system's ``clearances``: the real geometry's and, for the point masses, the
   arena's ``out_of_bounds``); the first negative one (in that order) is the violation;
4. success: every object within ``success_tolerance`` of its target centre, each moving slower
   than ``success_speed`` (point: ``|velocity|``; arm: gripper speed ``sqrt((x3 x2)^2 + x4^2)``),
   and no violation;
5. ``arrival_time`` of each object: the first time within the scenario's ``arrival_tolerance``
   (the paper's criterion, docs/corrections.md#arrival-tolerance), ``inf`` until then (a
   first-passage time that has not happened; unlike NaN it compares equal to itself, which
   Gymnasium's determinism checks need);
6. the RK4 step's reward (below) is added to the decision's; ``terminated = success or
   violation``; ``truncated`` when the step count reaches the scenario's ``n_steps``
   (``t = t_final``) without termination. Either ends the decision interval there: the
   ``substeps`` column (``info["substeps"]``) says how many RK4 steps ran.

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

**Per system**, everything here comes from the system's
:class:`~findpath_env.systems.base.KernelMaths`: the observation, speeds, target distances, the
task's clearances, L, its gradient, the barriers and the control law are its jitable functions,
which the kernels inline; the kernels are compiled once per maths (``KernelMaths.tag``), and one
build serves every number of objects.

**A gated residual** (``TaskConfig.residual_gate = "stalled"``, :data:`RESIDUAL_GATES`): the
residual is multiplied by the row's gate (memory ``M.gate``, 1 for ``"always"``, so the
product is the residual itself, bit for bit), which opens at the end of the decision where some
object, farther than ``success_tolerance`` from its target, has been slower than ``gate_speed``
for ``gate_duration`` (the per-object stall times follow the arrival times in the memory) and
stays open to the episode's end; a gated-out action costs nothing. ``out[i, O.gate]`` is the
gate after the step (``info["residual_active"]``).

**Typed layouts.** The config vector, the per-row memory and the step output are named
layouts (:data:`C`, :data:`M`, :data:`O` and :func:`output_columns`): the kernels read
``cfg[C.dt]`` and ``out[i, O.reward]``, every consumer reads the names. The output holds, after
the fixed columns, per object its distance to its target centre, speed, arrival time and control
cost, then the applied control (in action units: the held, clipped action in plain mode; the
first RK4 stage's ``clip(expert(s) + residual, -B, B) / B`` with the expert in the loop; 0 at a
reset) and the clearances. The shared shaping term and each object's own control cost let team
and individual rewards (PettingZoo) be composed without recomputing anything.
"""
from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import asdict, dataclass, field, fields
from types import SimpleNamespace

import numpy as np
from numba import get_num_threads, prange
from numba.extending import register_jitable

from findpath_env import integrate
from findpath_env._numba import MATHS_STAMP, borrowed, cached_kernel
from findpath_env.scenario import arrived, check_frame_skip
from findpath_env.systems import spec
from findpath_env.systems.base import KernelMaths

# ---------------------------------------------------------------------------- layouts
# Each layout is a namedtuple of plain ints (numba freezes them into the kernels as constants),
# its class defined here by name: the kernels' local helpers are pickled into numba's cache key
# with the globals they read, and a class that cannot be found by its name would be pickled by
# value with a per-process id, so every process would compile the kernels again.
ConfigIndex = namedtuple("ConfigIndex", (
    "dt", "expert_weight", "residual_scale", "success_tolerance", "success_speed",
    "arrival_tolerance", "radius", "shaping_weight", "gamma", "liapunov_cap", "success_bonus",
    "violation_penalty", "control_cost", "max_steps", "observation_limit", "frame_skip",
    "arena_radius", "liapunov_scale", "potential", "distance_scale", "residual_space",
    "residual_gate", "gate_speed", "gate_duration"))
#: the config vector built by :meth:`TaskConfig.vector`: ``cfg[C.dt]``
C = ConfigIndex(*range(len(ConfigIndex._fields)))
OutputIndex = namedtuple("OutputIndex", (
    "reward", "shaping", "cost", "terminated", "truncated", "success", "violation", "time",
    "liapunov", "liapunov_rate", "bad_action", "substeps", "gate"))
#: the fixed columns of the per-row step output (the per-object ones follow:
#: :func:`output_columns`): ``out[i, O.reward]``
O = OutputIndex(*range(len(OutputIndex._fields)))
FIXED_COLUMNS = len(O)
MemoryIndex = namedtuple("MemoryIndex", ("step", "potential", "gate"))
#: the per-row memory: step count, current potential, whether the residual acts (1) or not (0),
#: then each object's arrival time and, after those, how long it has been stalled (the gate's)
M = MemoryIndex(*range(len(MemoryIndex._fields)))
M_ARRIVAL = len(M)
#: the shaping potentials (``RewardConfig.potential``), coded as ``C.potential``
POTENTIALS = ("liapunov", "distance")
#: where the residual enters the expert in the loop (``TaskConfig.residual_space``), coded as
#: ``C.residual_space``: added to the law's control (``residual_scale * B * a``), or to the
#: accelerations the law demands (``residual_scale * a``, the systems' ``steered``)
RESIDUAL_SPACES = ("control", "acceleration")
#: when the residual acts (``TaskConfig.residual_gate``), coded as ``C.residual_gate``: at every
#: decision, or only once the expert has stalled: from the decision after some object, not yet
#: within ``success_tolerance`` of its target, has moved slower than ``gate_speed`` for
#: ``gate_duration`` (the system's trap thresholds), to the end of the episode. Until then the
#: episode is the expert's, exactly: a gated residual changes no episode the expert does not
#: get stuck in
RESIDUAL_GATES = ("always", "stalled")
#: rows of a row's scratch beyond the RK4 stages' (:data:`findpath_env.integrate.WORK_ROWS`)
(W_LO, W_HI, W_RESIDUAL, W_CONTROL, W_COSTS, W_OLD, W_NEW, W_GRADIENT, W_RATE,
 W_BARRIERS) = range(integrate.WORK_ROWS, integrate.WORK_ROWS + 10)
TASK_WORK_ROWS = integrate.WORK_ROWS + 10
#: rows of a parallel batch that share one scratch
CHUNK = 64


@dataclass(frozen=True)
class OutputColumns:
    """Where everything is in a row of the step output of ``n_objects`` objects with
    ``n_controls`` controls: the fixed columns (:data:`O`; ``columns.reward`` is ``O.reward``),
    then per object ``distance``, ``speed``, ``arrival`` and ``cost`` (``n_objects`` each, object
    order), the applied ``control`` (``n_controls``) and the ``clearance`` columns; ``width`` is
    the row's length. Every consumer reads these names (slices of the row), never positions."""

    n_objects: int
    n_controls: int
    clearance_names: tuple[str, ...]
    distance: slice = field(init=False)
    speed: slice = field(init=False)
    arrival: slice = field(init=False)
    cost: slice = field(init=False)
    control: slice = field(init=False)
    clearance: slice = field(init=False)
    width: int = field(init=False)

    def __post_init__(self):
        # computed once: the single env reads them at every step
        k, start = self.n_objects, FIXED_COLUMNS
        for i, name in enumerate(("distance", "speed", "arrival", "cost")):
            object.__setattr__(self, name, slice(start + i * k, start + (i + 1) * k))
        control = start + 4 * k
        object.__setattr__(self, "control", slice(control, control + self.n_controls))
        clearance = control + self.n_controls
        object.__setattr__(self, "clearance",
                           slice(clearance, clearance + len(self.clearance_names)))
        object.__setattr__(self, "width", clearance + len(self.clearance_names))

    def __getattr__(self, name: str):
        """The fixed columns by name: ``columns.reward`` is ``O.reward``."""
        if name in O._fields:
            return getattr(O, name)
        raise AttributeError(name)


def output_columns(n_objects: int, n_controls: int, clearance_names) -> OutputColumns:
    """The output layout (:class:`OutputColumns`)."""
    return OutputColumns(int(n_objects), int(n_controls), tuple(clearance_names))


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
    #: ``"always"`` or ``"stalled"`` (:data:`RESIDUAL_GATES`); the stall thresholds: speed
    #: (length per time unit) and duration (time units), the system's trap thresholds by default
    residual_gate: str = "always"
    gate_speed: float = 0.0
    gate_duration: float = math.inf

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
        if self.residual_gate not in RESIDUAL_GATES:
            raise ValueError(f"residual_gate must be one of {list(RESIDUAL_GATES)}, got "
                             f"{self.residual_gate!r}")
        if self.residual_gate != "always" and not self.expert_in_the_loop:
            raise ValueError(f"residual_gate={self.residual_gate!r} gates a residual on the "
                             f"expert: it needs expert_in_the_loop=True")
        for name in ("gate_speed", "gate_duration"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
                raise ValueError(f"{name} must be a number >= 0, got {v!r}")

    def vector(self) -> np.ndarray:
        """The float64 config vector indexed by :data:`C`."""
        r = self.reward
        v = np.empty(len(C))
        v[C.dt], v[C.max_steps] = self.dt, self.max_steps
        v[C.expert_weight] = 1.0 if self.expert_in_the_loop else 0.0
        v[C.residual_scale] = self.residual_scale if self.expert_in_the_loop else 1.0
        v[C.success_tolerance], v[C.success_speed] = self.success_tolerance, self.success_speed
        v[C.arrival_tolerance], v[C.radius] = self.arrival_tolerance, self.safety_radius
        v[C.shaping_weight], v[C.gamma], v[C.liapunov_cap] = r.shaping_weight, r.gamma, r.liapunov_cap
        v[C.success_bonus], v[C.violation_penalty] = r.success_bonus, r.violation_penalty
        v[C.control_cost] = r.control_cost
        v[C.observation_limit] = spec(self.system).observation_limit
        v[C.frame_skip], v[C.arena_radius] = self.frame_skip, self.arena_radius
        v[C.liapunov_scale] = r.liapunov_scale
        v[C.potential], v[C.distance_scale] = POTENTIALS.index(r.potential), r.distance_scale
        # steering needs the expert in the loop; the plain mode's action is the control itself
        v[C.residual_space] = RESIDUAL_SPACES.index(self.residual_space) if self.expert_in_the_loop else 0
        v[C.residual_gate] = RESIDUAL_GATES.index(self.residual_gate)
        v[C.gate_speed], v[C.gate_duration] = self.gate_speed, self.gate_duration
        return v


def violation_names(system: str) -> tuple[str, ...]:
    """Violation names by code (``out[:, VIOLATION]``): the task's clearances (the spec's
    ``task_clearance_names``: the real geometry's and, for the point masses, the arena's
    ``out_of_bounds``), then ``non_finite``."""
    return spec(system).task_clearance_names + ("non_finite",)


# ---------------------------------------------------------------------------- reward pieces
@register_jitable
def potential_floor(cfg):
    """The lowest value of the configured potential: where a violation ends an episode."""
    if cfg[C.potential] == 0.0:
        return -np.log1p(cfg[C.liapunov_cap] / cfg[C.liapunov_scale])
    return -2.0 * np.log1p(cfg[C.liapunov_cap])


@register_jitable
def distance_potential(d, cfg):
    """``-sum_k log(1 + min(d_k^2 / (2 l^2), cap))`` over the objects' distances ``d`` to their
    targets, ``l = distance_scale`` (summed in object order from 0)."""
    cap = cfg[C.liapunov_cap]
    k = 0.5 / (cfg[C.distance_scale] * cfg[C.distance_scale])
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
    if not L < cfg[C.liapunov_cap]:  # also catches NaN
        return potential_floor(cfg)
    return -np.log1p(L / cfg[C.liapunov_scale])


@register_jitable
def shaping_term(phi, phi_before, cfg):
    """``w (gamma Phi(s') - Phi(s))``."""
    return cfg[C.shaping_weight] * (cfg[C.gamma] * phi - phi_before)


@register_jitable
def add_substep_reward(reward, shaping, costs, success, violated, cfg):
    """``reward`` plus one RK4 step's ``shaping - sum_k costs_k`` (each object's control cost,
    subtracted in object order), ``+ bonus`` at a success, ``- penalty`` at a violation."""
    x = shaping
    for j in range(len(costs)):
        x = x - costs[j]
    reward = reward + x
    if success:
        reward += cfg[C.success_bonus]
    if violated:
        reward -= cfg[C.violation_penalty]
    return reward


# ---------------------------------------------------------------------------- kernels
def _build(maths: KernelMaths) -> SimpleNamespace:
    """The task kernels of one system's maths (its functions inlined as closure constants)."""
    sim = integrate.kernels(maths)
    rk4, stage_control = sim.rk4, sim.stage_control
    dynamics, gradient, liapunov, barriers = (maths.dynamics, maths.gradient, maths.liapunov,
                                              maths.barriers)
    n_barriers, target_distances, speeds = maths.n_barriers, maths.target_distances, maths.speeds
    observe, clearances = maths.observe, maths.clearances
    per_object, per_control = maths.object_state, maths.object_control
    n_clear = len(maths.clearance_names)
    tag = maths.tag

    @integrate.jitable_as(tag)
    def potential(s, p, L, cfg, row, dist, bar):
        """The configured potential at ``s`` (the distances are the row's ``dist`` columns;
        ``bar`` is scratch for the barriers)."""
        if cfg[C.potential] != 0.0:
            return distance_potential(row[dist:dist + len(s) // per_object], cfg)
        barriers(s, p, bar)
        return liapunov_potential(bar, L, cfg)

    @integrate.jitable_as(tag)
    def check(i, s_old, s, p, cfg, memory, out):
        """The columns of row ``i`` that every RK4 step needs (L, time, distances, speeds,
        arrival times, clearances, the collision swept from ``s_old``); returns the violation
        code (-1: none) and ``L(s)``."""
        n = len(s) // per_object
        nc = n * per_control
        row = out[i]
        L = liapunov(s, p)
        row[O.liapunov] = L if np.isfinite(L) else cfg[C.liapunov_cap]
        t = memory[i, M.step] * cfg[C.dt]
        row[O.time] = t
        dist, speed, arrival = FIXED_COLUMNS, FIXED_COLUMNS + n, FIXED_COLUMNS + 2 * n
        target_distances(s, p, row[dist:dist + n])
        speeds(s, p, row[speed:speed + n])
        tol = cfg[C.arrival_tolerance]
        for k in range(n):
            if memory[i, M_ARRIVAL + k] == np.inf and arrived(row[dist + k], tol):
                memory[i, M_ARRIVAL + k] = t
            row[arrival + k] = memory[i, M_ARRIVAL + k]
        base = FIXED_COLUMNS + 4 * n + nc
        clearances(s_old, s, p, cfg[C.radius], cfg[C.arena_radius], row[base:base + n_clear])
        code = -1
        for j in range(n_clear):
            if code < 0 and row[base + j] < 0.0:
                code = j
        return code, L

    @integrate.jitable_as(tag)
    def observe_row(i, s, p, u, cfg, obs, out, work):
        """What only the decision's last state needs: the observation and ``dL/dt`` under ``u``,
        the control the stage rule gives at ``s``."""
        observe(s, p, cfg[C.observation_limit], obs[i])
        grad, f = work[W_GRADIENT, :len(s)], work[W_RATE, :len(s)]
        gradient(s, p, grad)
        dynamics(s, u, p, f)
        rate = 0.0
        for j in range(len(s)):
            rate += grad[j] * f[j]
        out[i, O.liapunov_rate] = rate if np.isfinite(rate) else 0.0

    @integrate.jitable_as(tag)
    def reset_row(i, states, params, bound, cfg, memory, obs, out, w):
        states, params, bound, cfg = borrowed(states), borrowed(params), borrowed(bound), borrowed(cfg)
        memory, obs, out, w = borrowed(memory), borrowed(obs), borrowed(out), borrowed(w)
        s = states[i]
        p = params[i]
        b = bound[i]
        n = len(s) // per_object
        nc = len(b)
        lo, hi, r, u = w[W_LO, :nc], w[W_HI, :nc], w[W_RESIDUAL, :nc], w[W_CONTROL, :nc]
        memory[i, M.step] = 0.0
        memory[i, M.gate] = 1.0 if cfg[C.residual_gate] == 0.0 else 0.0
        for k in range(n):
            memory[i, M_ARRIVAL + k] = np.inf
            memory[i, M_ARRIVAL + n + k] = 0.0  # stalled for
        for j in range(nc):
            lo[j] = -b[j]
            hi[j] = b[j]
            r[j] = 0.0
        stage_control(s, p, r, cfg[C.expert_weight], lo, hi, cfg[C.residual_space],
                      w[integrate.W_EXPERT, :len(s)], u)
        code, L = check(i, s, s, p, cfg, memory, out)
        observe_row(i, s, p, u, cfg, obs, out, w)
        memory[i, M.potential] = potential(s, p, L, cfg, out[i], FIXED_COLUMNS,
                                           w[W_BARRIERS, :n_barriers(n)])
        for j in range(O.violation):  # reward .. success: nothing happened yet
            out[i, j] = 0.0
        cost, control = FIXED_COLUMNS + 3 * n, FIXED_COLUMNS + 4 * n
        for k in range(n):
            out[i, cost + k] = 0.0
        for j in range(nc):  # no control applied yet
            out[i, control + j] = 0.0
        out[i, O.violation] = -1.0
        out[i, O.bad_action] = 0.0
        out[i, O.substeps] = 0.0
        out[i, O.gate] = memory[i, M.gate]

    @integrate.jitable_as(tag)
    def step_row(i, states, params, actions, bound, cfg, memory, obs, out, w):
        # borrowed: the row views and the calls below skip reference counting (findpath_env._numba)
        states, params, actions, bound = borrowed(states), borrowed(params), borrowed(actions), borrowed(bound)
        cfg, memory, obs, out, w = borrowed(cfg), borrowed(memory), borrowed(obs), borrowed(out), borrowed(w)
        a = actions[i]
        nc = len(a)
        for j in range(nc):
            if not np.isfinite(a[j]):
                out[i, O.bad_action] = 1.0
                return
        out[i, O.bad_action] = 0.0
        s = states[i]
        p = params[i]
        b = bound[i]
        m = len(s)
        n = m // per_object
        lo, hi, r, u = w[W_LO, :nc], w[W_HI, :nc], w[W_RESIDUAL, :nc], w[W_CONTROL, :nc]
        costs, s_old, new = w[W_COSTS, :n], w[W_OLD, :m], w[W_NEW, :m]
        bar = w[W_BARRIERS, :n_barriers(n)]
        gate = memory[i, M.gate]  # 1.0 unless a gated residual waits for a stall: k * 1.0 is k
        k = cfg[C.residual_scale] * gate
        weight = cfg[C.expert_weight]
        steer = cfg[C.residual_space]
        c = 0.25 * cfg[C.control_cost]
        control = FIXED_COLUMNS + 4 * n
        for q in range(n):
            square = 0.0
            for d in range(per_control):
                j = q * per_control + d
                aj = min(max(a[j], -1.0), 1.0)
                lo[j] = -b[j]
                hi[j] = b[j]
                # steering: accelerations added inside the law, not controls after it
                r[j] = k * aj if steer != 0.0 else k * aj * b[j]
                square = square + aj * aj
                if weight == 0.0:  # the held action itself is the control in action units
                    out[i, control + j] = k * aj  # (u / B would round it)
            # per RK4 step: a held action costs k times over k steps; a gated-out one nothing
            costs[q] = c * square * gate
        floor = potential_floor(cfg)
        tol, vmax = cfg[C.success_tolerance], cfg[C.success_speed]
        reward = shaping_sum = 0.0
        success = terminated = truncated = False
        code = -1
        n_sub = 0
        # the decision interval: the action (plain mode) or the residual (expert in the loop, the
        # expert still recomputed in every RK4 stage) is held for frame_skip RK4 steps; safety and
        # success are checked after every one, and the first that ends the episode ends the loop
        for _ in range(int(cfg[C.frame_skip])):
            for j in range(m):  # loops: numba's slice assignment checks for overlap and copies
                s_old[j] = s[j]
            rk4(s_old, p, r, weight, lo, hi, cfg[C.dt], steer, w, new, u)  # u: the first stage's
            if n_sub == 0 and weight != 0.0:  # the control at the decision's start, in action units
                for j in range(nc):
                    out[i, control + j] = u[j] / b[j]
            finite = True
            for j in range(m):
                finite = finite and np.isfinite(new[j])
            if finite:
                for j in range(m):
                    s[j] = new[j]
            memory[i, M.step] += 1.0
            n_sub += 1
            code, L = check(i, s_old, s, p, cfg, memory, out)
            if not finite:
                code = n_clear  # "non_finite", after the clearances
            # a violation ends the episode at the potential's floor: whatever state it ends in,
            # a violation can never be worth more than staying put (see the module docstring)
            phi = floor if code >= 0 else potential(s, p, L, cfg, out[i], FIXED_COLUMNS, bar)
            shaping = shaping_term(phi, memory[i, M.potential], cfg)
            memory[i, M.potential] = phi
            shaping_sum += shaping
            success = code < 0
            for q in range(n):
                success = (success and out[i, FIXED_COLUMNS + q] < tol
                           and out[i, FIXED_COLUMNS + n + q] < vmax)
            reward = add_substep_reward(reward, shaping, costs, success, code >= 0, cfg)
            terminated = success or code >= 0
            truncated = not terminated and memory[i, M.step] >= cfg[C.max_steps]
            if terminated or truncated:
                break
        if weight != 0.0:  # the control rule at the last state (a held control stays as it is)
            stage_control(s, p, r, weight, lo, hi, steer, w[integrate.W_EXPERT, :m], u)
        observe_row(i, s, p, u, cfg, obs, out, w)
        out[i, O.reward], out[i, O.shaping] = reward, shaping_sum
        total = 0.0
        for q in range(n):
            out[i, FIXED_COLUMNS + 3 * n + q] = n_sub * costs[q]
            total += n_sub * costs[q]
        out[i, O.cost] = total
        out[i, O.terminated] = 1.0 if terminated else 0.0
        out[i, O.truncated] = 1.0 if truncated else 0.0
        out[i, O.success] = 1.0 if success else 0.0
        out[i, O.violation] = code
        out[i, O.substeps] = n_sub
        if gate == 0.0:  # the gate waits: has some object stalled away from its target?
            stalled = False
            for q in range(n):
                t = M_ARRIVAL + n + q
                slow = out[i, FIXED_COLUMNS + n + q] < cfg[C.gate_speed]
                memory[i, t] = memory[i, t] + n_sub * cfg[C.dt] if slow and \
                    out[i, FIXED_COLUMNS + q] >= tol else 0.0
                stalled = stalled or memory[i, t] >= cfg[C.gate_duration] - 1e-12
            if stalled:
                memory[i, M.gate] = 1.0
        out[i, O.gate] = memory[i, M.gate]

    # error_model="numpy": a division by zero near an antitarget gives inf/NaN (caught by the
    # non-finite guards above) instead of raising ZeroDivisionError; the maths' source stamp in
    # the closure keys numba's on-disk cache on the maths they inline (findpath_env._numba)
    stamp = f"{tag}_{MATHS_STAMP}"

    # the scratch ``work`` (TASK_WORK_ROWS, width) is one row's, reused row after row: a
    # scratch per row would be a buffer the size of the batch, walked through once per step
    @cached_kernel(tag, error_model="numpy")
    def step_one(states, params, actions, bound, cfg, memory, obs, out, work):
        if len(stamp) == 0:
            return
        step_row(0, states, params, actions, bound, cfg, memory, obs, out, work)

    @cached_kernel(tag, parallel=True, error_model="numpy")
    def step_batch(states, params, actions, bound, cfg, memory, obs, out, work, active):
        """``step_rows`` in parallel: the rows in chunks of ``CHUNK``, one scratch per chunk."""
        if len(stamp) == 0:
            return
        rows = states.shape[0]
        for c in prange((rows + CHUNK - 1) // CHUNK):
            scratch = np.empty_like(work)
            for i in range(c * CHUNK, min(rows, (c + 1) * CHUNK)):
                if active[i]:
                    step_row(i, states, params, actions, bound, cfg, memory, obs, out, scratch)

    @cached_kernel(tag, error_model="numpy")
    def step_rows(states, params, actions, bound, cfg, memory, obs, out, work, active):
        """``step_batch`` on the calling thread: with one numba thread the parallel kernel only
        adds its launch and a longer first compile (bit for bit: rows are independent)."""
        if len(stamp) == 0:
            return
        for i in range(states.shape[0]):
            if active[i]:
                step_row(i, states, params, actions, bound, cfg, memory, obs, out, work)

    @cached_kernel(tag, error_model="numpy")
    def reset_rows(rows, states, params, bound, cfg, memory, obs, out, work):
        if len(stamp) == 0:
            return
        for i in rows:
            reset_row(i, states, params, bound, cfg, memory, obs, out, work)

    return SimpleNamespace(step_one=step_one, step_batch=step_batch, step_rows=step_rows,
                           reset_rows=reset_rows)


_BUILDS: dict[str, SimpleNamespace] = {}


class TaskKernels:
    """The compiled task of one system's maths for ``n_objects`` objects, and its buffers.

    Buffers (:meth:`buffers`; all C-contiguous, rows = environments): ``states`` (R, S),
    ``params`` (R, P), ``actions`` and ``bound`` (R, A), ``memory`` (R, M_ARRIVAL + 2 K) float64,
    ``obs`` (R, n_obs) float32, ``out`` (R, ``columns.width``) float64, ``work`` one row's
    scratch (the kernels reuse it row after row). ``cfg`` is :meth:`TaskConfig.vector`.

    * :meth:`step_one` steps row 0 serially (the single env's hot path);
    * :meth:`step` steps the rows where ``active`` (R,) bool is true (in parallel with more than
      one numba thread, else serially: bit for bit the same, rows are independent);
    * :meth:`reset` starts new episodes at the given rows' current states.
    """

    def __init__(self, maths: KernelMaths, n_objects: int, n_params: int, n_obs: int):
        self.maths = maths
        self.n_objects = int(n_objects)
        self.n_state = self.n_objects * maths.object_state
        self.n_controls = self.n_objects * maths.object_control
        self.n_params, self.n_obs = int(n_params), int(n_obs)
        self.n_barriers = int(maths.n_barriers(self.n_objects))
        self.clearance_names = maths.clearance_names
        #: violation names by code (``out[:, O.violation]``): the clearances, then ``non_finite``
        self.violation_names = maths.clearance_names + ("non_finite",)
        self.columns = output_columns(self.n_objects, self.n_controls, maths.clearance_names)
        self.n_out = self.columns.width
        if maths.tag not in _BUILDS:
            _BUILDS[maths.tag] = _build(maths)
        self._k = _BUILDS[maths.tag]

    def buffers(self, rows: int) -> SimpleNamespace:
        """Fresh zeroed buffers for ``rows`` rows."""
        width = max(self.n_state, self.n_barriers, 1)
        return SimpleNamespace(
            states=np.zeros((rows, self.n_state)), params=np.zeros((rows, self.n_params)),
            actions=np.zeros((rows, self.n_controls)), bound=np.zeros((rows, self.n_controls)),
            memory=np.zeros((rows, M_ARRIVAL + 2 * self.n_objects)),
            obs=np.zeros((rows, self.n_obs), dtype=np.float32), out=np.zeros((rows, self.n_out)),
            work=np.zeros((TASK_WORK_ROWS, width)),
        )

    def step_one(self, b: SimpleNamespace, cfg: np.ndarray) -> None:
        """One decision of row 0 of the buffers ``b``."""
        self._k.step_one(*self.step_one_arguments(b, cfg))

    def step_one_kernel(self):
        """The compiled kernel behind :meth:`step_one`, for a caller that steps one env many
        times with the same buffers: ``kernel(*step_one_arguments(b, cfg))`` skips a Python
        call and nine attribute lookups per step (the single env's hot path)."""
        return self._k.step_one

    @staticmethod
    def step_one_arguments(b: SimpleNamespace, cfg: np.ndarray) -> tuple:
        return (b.states, b.params, b.actions, b.bound, cfg, b.memory, b.obs, b.out, b.work)

    def step(self, b: SimpleNamespace, cfg: np.ndarray, active: np.ndarray) -> None:
        """One decision of every active row of ``b``."""
        kernel = self._k.step_batch if get_num_threads() > 1 else self._k.step_rows
        kernel(b.states, b.params, b.actions, b.bound, cfg, b.memory, b.obs, b.out, b.work, active)

    def reset(self, rows: np.ndarray, b: SimpleNamespace, cfg: np.ndarray) -> None:
        """New episodes at ``rows`` (int64 indices) from their current states and parameters."""
        self._k.reset_rows(rows, b.states, b.params, b.bound, cfg, b.memory, b.obs, b.out, b.work)


_TASKS: dict[tuple[str, int], TaskKernels] = {}


def get_task(maths: KernelMaths, n_objects: int, n_params: int, n_obs: int) -> TaskKernels:
    """The (shared) :class:`TaskKernels` of a system's maths for ``n_objects`` objects."""
    key = (maths.tag, int(n_objects))
    if key not in _TASKS:
        _TASKS[key] = TaskKernels(maths, n_objects, n_params, n_obs)
    return _TASKS[key]
