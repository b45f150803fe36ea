# The hard tier of FindPath2Arm-v0: as arm_random.yaml with the targets jittered by +-0.2 m
# instead of +-0.05 m. The expert is trapped in about half the episodes: both grippers stop
# (an equilibrium of its Liapunov flow) about 1.5 m from their targets, typically when a target
# sits toward the other robot's base (success falls from 73 % to 9 % as p1's x goes from -0.2 to
# +0.2). A longer horizon does not help (t_final 60: the same rate).
# The expert's measured rates: docs/environments.md (the difficulty tiers) and results/expert_tiers.md.
#
# Random two-arm scenarios around the paper's Example 3 (docs/models.md#arms), for FindPath2Arm-v0.
# Everything not sampled below (bases, radii, masses, beta, convergence, saturation, joint and
# speed limits, RK4 step, control bound, arrival tolerance, link radius) comes from `base`.
# Each sample is drawn uniformly from the boxes below and redrawn until it is admissible: outside
# every Liapunov antitarget and limit (all V_k, W_k > 0), clear on real geometry
# (docs/corrections.md#real-geometry), and with both targets reachable
# (min_extension < |p_i - b_i| < max_extension).
name: arm_random-hard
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
  # only target centres can be sampled: the observation carries them
  parameters:
    p1: {low: [-0.2, 0.4], high: [0.2, 0.8]}
    p2: {low: [-0.2, -0.8], high: [0.2, -0.4]}
  initial_state:       # x1 (rad), x2 (rad/s), x3 (m), x4 (m/s), y1, y2, y3, y4
    low:  [3.53, -0.2, 1.3, -0.2, 0.39, -0.2, 1.3, -0.2]
    high: [4.32,  0.2, 1.9,  0.2, 1.18,  0.2, 1.9,  0.2]
max_tries: 1000
