# The swap tier of FindPath2Arm-v0: the paper's Example 3 crossing (docs/models.md#arms). Both
# arms start pointing away from the middle and must swing round and pass each other's links
# (one retracts while the other slips past its gripper). Until this tier was split off it was the
# default distribution. The expert succeeds 98-99 % here, while PPO from scratch with the packaged
# settings learns 0 %: it parks one gripper on its target, which blocks the other's passage
# (docs/research/default-tiers.md). This is where learning from the expert (residual RL, BC, DAgger)
# matters. The control bound and decision interval are the default tier's; they were first
# measured on this distribution (results/expert_bound_FindPath2Arm-v0_random-swap.md,
# results/expert_frame_skip_FindPath2Arm-v0_random-swap.md).
#
# Random two-arm scenarios around the paper's Example 3 (paper Table 3), for FindPath2Arm-v0.
# Everything not sampled below (bases, radii, masses, beta, convergence, saturation, joint and
# speed limits, RK4 step, control bound, arrival tolerance, link radius) comes from `base`.
# Each sample is drawn uniformly from the boxes below and redrawn until it is admissible: outside
# every Liapunov antitarget and limit (all V_k, W_k > 0), clear on real geometry
# (docs/corrections.md#real-geometry), and with both targets reachable
# (min_extension < |p_i - b_i| < max_extension).
name: arm_random-swap
system: arm
base: example3
description: >
  Robot 1 (base left) starts pointing away to the left and robot 2 (base right) to the right, as
  in Example 3, with jittered targets between the bases, angles, extensions and speeds; the arms
  must swing round and pass each other's links to swap sides.
t_final: 30.0
control_bound: [4.5, 0.9, 4.5, 0.9]   # as the default tier (arm_random.yaml)
frame_skip: 5                         # as the default tier
sample:
  # only target centres can be sampled: the observation carries them. Keep the jitter small: the
  # expert's Liapunov flow has trapping equilibria (one arm parks behind the other's link); with
  # +-0.2 m target jitter only about a third of the samples reach both targets in 30 s.
  parameters:
    p1: {low: [-0.05, 0.55], high: [0.05, 0.65]}
    p2: {low: [-0.05, -0.65], high: [0.05, -0.55]}
  initial_state:       # x1 (rad), x2 (rad/s), x3 (m), x4 (m/s), y1, y2, y3, y4
    low:  [3.53, -0.2, 1.3, -0.2, 0.39, -0.2, 1.3, -0.2]
    high: [4.32,  0.2, 1.9,  0.2, 1.18,  0.2, 1.9,  0.2]
max_tries: 1000
