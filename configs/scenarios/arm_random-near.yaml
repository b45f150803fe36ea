# Starts near the targets, with the default tier's targets (arm_random.yaml), for FindPath2Arm-v0.
# Not a benchmark tier: a start distribution for learning from scratch, mixed with the default
# tier in arm_random-plus-near.yaml. Robot 1's base is at (-1.5, 0) and its target near (0, 0.6)
# (angle 0.38 rad, reach 1.62 m); robot 2's at (1.5, 0) and near (0, -0.6) (3.52 rad, 1.62 m):
# the angles below are within 0.8 rad of those, the extensions the default tier's, so some starts
# are a few centimetres from the targets and a learner's first successes come from its own
# exploration, without the expert (docs/research/time-to-a-good-policy.md).
name: arm_random-near
system: arm
base: example3
description: >
  Each arm starts within 0.8 rad of its target's angle, at the default tier's extensions and
  speeds, with the default tier's jittered targets.
t_final: 30.0                       # as the default tier (one MDP with it)
control_bound: [4.5, 0.9, 4.5, 0.9] # as the default tier
frame_skip: 5                       # as the default tier
sample:
  parameters:          # the default tier's
    p1: {low: [-0.05, 0.55], high: [0.05, 0.65]}
    p2: {low: [-0.05, -0.65], high: [0.05, -0.55]}
  initial_state:       # x1 (rad), x2 (rad/s), x3 (m), x4 (m/s), y1, y2, y3, y4
    low:  [-0.4, -0.2, 1.2, -0.2, 2.7, -0.2, 1.2, -0.2]
    high: [ 1.2,  0.2, 1.9,  0.2, 4.3,  0.2, 1.9,  0.2]
max_tries: 1000
