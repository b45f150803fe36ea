# The default random two-arm scenarios of FindPath2Arm-v0, around the paper's Example 3
# (paper Table 3, docs/models.md#arms): the bases, targets and arms of Example 3, with the two
# arms starting at any angle. Some starts need the arms to pass each other's links (the Example 3
# crossing, kept alone in the `random-swap` tier), others reach their targets without meeting.
# Everything not sampled below (bases, radii, masses, beta, convergence, saturation, joint and
# speed limits, RK4 step, arrival tolerance, link radius) comes from `base`.
# Each sample is drawn uniformly from the boxes below and redrawn until it is admissible: outside
# every Liapunov antitarget and limit (all V_k, W_k > 0), clear on real geometry
# (docs/corrections.md#real-geometry), and with both targets reachable
# (min_extension < |p_i - b_i| < max_extension).
# The expert's measured rates on every tier: results/expert_tiers.md.
name: arm_random
system: arm
base: example3
description: >
  Robot 1 (base left) and robot 2 (base right) start at uniformly random angles, with jittered
  targets between the bases, extensions and speeds; depending on the start, the arms reach their
  targets directly or must swing round and pass each other's links.
t_final: 30.0
# The action bound, chosen by measurement: the smallest at which the clipped expert, held over the
# env's decision interval, keeps its success rate within one point of the paper's 15 N m / 3 N
# (results/expert_bound_FindPath2Arm-v0.md).
control_bound: [4.5, 0.9, 4.5, 0.9]
# The decision interval, chosen by measurement: the largest at which the held expert keeps its
# success within one point of one RK4 step per decision (results/expert_frame_skip_FindPath2Arm-v0.md):
# 600 decisions per episode.
frame_skip: 5
sample:
  # only target centres can be sampled: the observation carries them
  parameters:
    p1: {low: [-0.05, 0.55], high: [0.05, 0.65]}
    p2: {low: [-0.05, -0.65], high: [0.05, -0.55]}
  initial_state:       # x1 (rad), x2 (rad/s), x3 (m), x4 (m/s), y1, y2, y3, y4
    low:  [0.0,     -0.2, 1.2, -0.2, 0.0,     -0.2, 1.2, -0.2]
    high: [6.28319,  0.2, 1.9,  0.2, 6.28319,  0.2, 1.9,  0.2]
max_tries: 1000
