r"""``FindPath2Point-v0``: two point masses find their targets around each other (paper §3).

## Description

Two point masses move in the plane (double integrators). Each must reach its own target disk
while avoiding the other's target and the other object. This is the paper's Section 3
(Vanualailai, Ha & Nakagiri 1998), docs/models.md#point-masses; the maths is
:mod:`findpath_env.systems.point_masses.point`::

    x1' = x2, x2' = u1, x3' = x4, x4' = u2         object 1 at (x1, x3)
    y1' = y2, y2' = v1, y3' = y4, y4' = v2         object 2 at (y1, y3)

integrated with classical RK4 at the scenario's ``dt``. One ``step`` is one *decision*: the
action is held for ``frame_skip`` RK4 steps (default: the scenario's; 5 on the random tiers,
a decision every 0.15 time units, 267 decisions in their 40 time units; 1 on the paper examples,
whose bound of 150 lets the expert command accelerations that a held action overshoots:
the held expert fails Example 1 at 10). Safety and success are checked after every RK4 step, and the first that ends the
episode ends the decision there (``info["substeps"]``).

## Action space

``Box(-1, 1, (4,), float32)``: the normalised accelerations ``(u1, u2, v1, v2) / B`` with
``B = scenario.control_bound``: 150 on every paper example, where the expert peaks at 100, so it
is never clipped there; 15 on the random tiers (the held, clipped expert keeps its success within
one point down to 3, ``results/expert_bound_*``, but PPO from scratch learnt nothing at 3 and
reached 100 % at 15: the measurements in ``configs/scenarios/point_random.yaml``). Actions outside ``[-1, 1]`` are clipped to it; so the applied control
never exceeds ``B``. With ``expert_in_the_loop=True`` the action is a *residual*: the control
applied in every RK4 stage is ``clip(expert(s) + residual_scale * B * a, -B, B)``; a zero action
reproduces the paper's closed loop exactly.

## Observation space

``Box(-1000, 1000, (14,), float32)`` (values are clipped to it; the expert stays within 60):

| Num | Observation | Num | Observation |
|-----|-------------|-----|-------------|
| 0, 1 | object 1 relative to its target, ``(x1, x3) - p1`` | 8, 9 | object 1 relative to target 2, ``(x1, x3) - p2`` |
| 2, 3 | velocity of object 1, ``(x2, x4)`` | 10, 11 | object 2 relative to target 1, ``(y1, y3) - p1`` |
| 4, 5 | object 2 relative to its target, ``(y1, y3) - p2`` | 12, 13 | object 2 relative to object 1, ``(y1 - x1, y3 - x3)`` |
| 6, 7 | velocity of object 2, ``(y2, y4)`` | | |

The problem is translation invariant, so these relative positions (with the fixed radii, beta and
convergence parameters of the scenario) determine the state and the randomised targets: the task
is Markov under the random distribution, and :class:`agents.expert.LiapunovExpert` recovers the
control law from them.

## Rewards

Liapunov potential shaping plus success bonus, violation penalty and control cost, see
:mod:`findpath_env.envs.task` (:class:`~findpath_env.envs.task.RewardConfig`).

## Starting state

``scenario="random"`` (default): targets and initial state drawn from
``configs/scenarios/point_random.yaml`` (around Example 1, every sample admissible);
``"example1"``/``"example2"`` or a YAML path: the scenario's fixed initial state.
``reset(options={"state": s})`` starts from the paper-ordered state ``s``; on the random scenario
the targets are still drawn (seeded) and ``s`` replaces only the drawn initial state, validated
against those targets.

## Episode end

* ``terminated`` on success — both objects within ``success_tolerance`` of their target centres
  (default 1.4, the paper examples' arrival tolerance; ``"scenario"`` takes the scenario's) and
  slower than ``success_speed`` (default 1.0) — or on a violation of the *real* geometry
  (docs/corrections.md#real-geometry):
  ``collision`` (objects are discs of ``safety.object_radius``: centre distance < 2 radius) or
  ``target`` (an object's centre inside the other's target disk), ``out_of_bounds`` (the arena:
  an object farther than ``safety.arena_radius``, default 45, from the targets' midpoint; the
  expert goes at most 29 from it) or ``non_finite`` (the RK4 step left the floats; the last
  finite state is kept);
* ``truncated`` at the scenario's ``t_final`` (``scenario.n_steps`` steps; internal counter).

## Info

``is_success``, ``time``, ``substeps`` (RK4 steps this decision ran), ``residual_active`` (whether the action acts: always,
but with ``residual_gate="stalled"`` only once the expert has stalled), ``arrival_time`` (``{"object_0", "object_1"}``: first time within the
scenario's ``arrival_tolerance``, ``inf`` before), ``clearance`` (``{"collision", "target",
"out_of_bounds"}``, length units, < 0 is a violation), ``violation`` (its name or ``""``), ``liapunov`` (L), ``liapunov_rate``
(dL/dt under the current control rule).

## Arguments

``gymnasium.make("FindPath2Point-v0", scenario="random", frame_skip=None, expert_in_the_loop=False,
residual_scale=1.0, success_tolerance=None, success_speed=None, reward=None, render_mode=None,
residual_space="control")``; ``residual_space="acceleration"`` adds ``residual_scale * a`` to the
law's accelerations instead of ``residual_scale * B * a`` to its control (for unit masses without
saturation the same law, at another scale: see ``FindPath2Arm-v0``, where it differs);
``residual_gate="stalled"`` (with the expert in the loop) holds the residual back until the
expert is stuck: from the decision after some object, not yet within ``success_tolerance`` of its
target, has moved slower than the trap speed (0.05) for the trap duration (3 time units) to the
end of the episode; until then the episode is the expert's whatever the actions, and
``info["residual_active"]`` says which it is (:data:`findpath_env.envs.task.RESIDUAL_GATES`);
``scenario`` is a tier (``"random"``, ``"random-hard"``), a paper example or a YAML path;
``frame_skip=None`` takes the scenario's (an integer in ``[1, n_steps]`` otherwise).
"""

from __future__ import annotations

from findpath_env.envs.base import FindPathEnv
from findpath_env.systems.point_masses import point


class FindPath2PointEnv(FindPathEnv):
    __doc__ = __doc__
    system_name = point.NAME
    default_success = point.SPEC.success_defaults
