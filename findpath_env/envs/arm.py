r"""``FindPath2Arm-v0``: two revolute-prismatic arms swap sides around each other (paper §4).

## Description

Two planar arms, each a revolute joint at a fixed base and a prismatic joint, must bring their
grippers to their targets without touching each other (paper §4, docs/models.md#arms; the maths
is :mod:`findpath_env.systems.arms.arm`)::

    x1' = x2,  x2' = (u1 - 2 m2 x2 x3 x4) / (m1 r1^2 + m2 x3^2)     angle x1, extension x3
    x3' = x4,  x4' = (u2 + m2 x2^2 x3) / m2                          (robot 2: y, v, m3, m4, r2)

integrated with classical RK4 at the scenario's ``dt``. Gripper 1 is ``P = b1 + x3 (cos x1,
sin x1)``, gripper 2 ``Q = b2 + y3 (cos y1, sin y1)``. One ``step`` is one *decision*: the
action is held for ``frame_skip`` RK4 steps (default: the scenario's; 5 on the random tiers, a
decision every 0.05 s: 600 decisions in 30 s; 1 on the paper examples; the held expert keeps 99 % success up to 5 and drops to 67 % at 8 and 37 % at 10,
``results/expert_frame_skip_FindPath2Arm-v0.md``, so the arms get twice the points' 300-decision
budget); safety and success are checked after every RK4 step (``info["substeps"]``).

## Action space

``Box(-1, 1, (4,), float32)``: normalised ``(u1, u2, v1, v2) / B``, torque and linear force of
each robot, ``B = scenario.control_bound`` (15 N m and 3 N on the paper examples: with the
paper's acceleration saturation the expert needs at most ``m1 r1^2 + m2 x3^2 + 2 m2 |x2 x3 x4|
<= 15`` and ``m2 (1 + x2^2 x3) <= 3`` inside the joint and speed limits, so it is never clipped
there); 4.5 N m and 0.9 N on the random distributions, chosen as for the points (``results/expert_bound_*``).
Actions outside ``[-1, 1]`` are clipped. With ``expert_in_the_loop=True`` the action is a
residual: ``clip(expert(s) + residual_scale * B * a, -B, B)`` in every RK4 stage; a zero action
reproduces the paper's closed loop exactly. With ``residual_space="acceleration"`` as well, the
residual steers the law instead: ``residual_scale * a`` (accelerations) is added to the numerators
of the accelerations the law (8)-(11) demands, before its speed-barrier factors and its saturation
(``systems/arms/arm.py: steered_control``), so that it fades as a joint nears its speed limit, where a
torque added after the law pushes the joint through it (``tests/test_residual_space.py``).

## Observation space

``Box(-10, 10, (24,), float32)`` (values are clipped to it):

| Num | Observation | Num | Observation |
|-----|-------------|-----|-------------|
| 0, 1 | ``cos x1, sin x1`` | 10-13 | ``P - p1``, ``Q - p2`` (grippers relative to their targets) |
| 2, 3, 4 | ``x2, x3, x4`` | 14-17 | ``P - p2``, ``Q - p1`` (relative to the other's target) |
| 5, 6 | ``cos y1, sin y1`` | 18-21 | ``P - b2``, ``Q - b1`` (relative to the other's base) |
| 7, 8, 9 | ``y2, y3, y4`` | 22, 23 | ``Q - P`` |

Bases, radii, masses, beta, convergence and limits are fixed by the scenario; the targets (the
only randomised geometry) follow from the grippers and rows 10-13, so the task is Markov under the
random distribution and :class:`agents.expert.LiapunovExpert` recovers the control law.

## Rewards

Liapunov potential shaping plus success bonus, violation penalty and control cost, see
:mod:`findpath_env.envs.task` (:class:`~findpath_env.envs.task.RewardConfig`).

## Starting state

``scenario="random"`` (default): targets and initial state drawn from
``configs/scenarios/arm_random.yaml`` (Example 3's bases and targets, both arms starting at any
angle, every sample admissible); ``"random-swap"``: only Example 3's crossing (both arms start
pointing away from the middle); ``"random-hard"``: the crossing with targets jittered by ±0.2 m,
where the expert is trapped in about half the episodes;
``"example3"``/``"example4"`` or a YAML path: the scenario's fixed initial state.
``reset(options={"state": s})`` starts from the paper-ordered state ``s``; on the random scenario
the targets are still drawn (seeded) and ``s`` replaces only the drawn initial state, validated
against those targets.

## Episode end

* ``terminated`` on success — both grippers within ``success_tolerance`` of their targets
  (default 0.05 m, half the paper's target radius: the paper's own 0.001 m criterion takes about
  29 s of simulated time, the 0.05 m disk about 15 s on Example 3; ``"scenario"`` selects the
  scenario's ``arrival_tolerance``) with gripper speeds ``sqrt((x3 x2)^2 + x4^2)`` below
  ``success_speed`` (default 0.05 m/s) — or on a violation of the real geometry
  (docs/corrections.md#real-geometry), links being capsules of ``safety.link_radius`` from base
  centre to gripper: ``base`` (gripper in the
  other's base disk), ``segment`` (gripper on the other's link), ``links`` (the links touch),
  ``extension``, ``angular_speed``, ``linear_speed`` (joint and speed limits: they bound the arms'
  workspace, so the arms need no separate arena), ``non_finite``;
* ``truncated`` at the scenario's ``t_final`` (``scenario.n_steps`` steps; internal counter).

## Info

``is_success``, ``time``, ``substeps``, ``arrival_time`` (``{"robot_0", "robot_1"}``: first time within the
scenario's ``arrival_tolerance``, ``inf`` before), ``clearance`` (one per violation type above except
``non_finite``; metres, rad/s, m/s), ``violation`` (name or ``""``), ``liapunov``,
``liapunov_rate``.

## Arguments

As ``FindPath2Point-v0``: ``scenario`` (tier ``"random"``/``"random-hard"``, example or path),
``frame_skip`` (default: the scenario's), ``expert_in_the_loop``, ``residual_scale``,
``residual_space`` (``"control"``, the default, or ``"acceleration"``), ``residual_gate``
(``"always"`` or ``"stalled"``: the residual waits until a gripper has been slower than 0.002 for
3 time units away from its target), ``success_tolerance``, ``success_speed``, ``reward``,
``render_mode``.
"""

from __future__ import annotations

from findpath_env.envs.base import FindPathEnv
from findpath_env.systems.arms import arm


class FindPath2ArmEnv(FindPathEnv):
    __doc__ = __doc__
    system_name = arm.NAME
    default_success = arm.SPEC.success_defaults
