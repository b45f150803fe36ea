# Random two-arm scenarios around the paper's Example 3 (paper Table 3), for FindPath2Arm-v0.
# Everything not sampled below (bases, radii, masses, beta, convergence, saturation, joint and
# speed limits, RK4 step, control bound, arrival tolerance, link radius) comes from `base`.
# Each sample is drawn uniformly from the boxes below and redrawn until it is admissible: outside
# every Liapunov antitarget and limit (all V_k, W_k > 0), clear on real geometry
# (docs/corrections.md#real-geometry), and with both targets reachable
# (min_extension < |p_i - b_i| < max_extension).
name: arm_random
system: arm
base: example3
description: >
  Robot 1 (base left) starts pointing away to the left and robot 2 (base right) to the right, as
  in Example 3, with jittered targets between the bases, angles, extensions and speeds; the arms
  must swing round and pass each other's links to swap sides.
t_final: 30.0
# The action bound, chosen by measurement: the smallest at which the clipped expert, held over the
# env's decision interval (frame_skip 5), keeps its success rate within one point of the paper's
# 15 N m / 3 N (98.4 % at 0.3 of it, 99.0 % at 1.0, 87 % at 0.2; results/expert_bound_FindPath2Arm-v0.md).
control_bound: [4.5, 0.9, 4.5, 0.9]
# The decision interval, chosen by measurement: the largest at which the held expert keeps its
# success within one point of one RK4 step per decision (99.0 % at 5, 66.7 % at 8, 37 % at 10;
# results/expert_frame_skip_FindPath2Arm-v0.md): 600 decisions per episode.
frame_skip: 5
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
