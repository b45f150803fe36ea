# Starts anywhere in the arena, nearly at rest, with the default tier's targets (point_random.yaml),
# for FindPath2Point-v0. Not a benchmark tier: a start distribution for learning from scratch,
# mixed with the default tier in point_random-plus-anywhere.yaml. Some of its starts are a few
# length units from the targets, some have a free straight path, some are the default tier's
# blocked crossing, so a learner's first successes come from its own exploration, without the
# expert (docs/research/time-to-a-good-policy.md says what it changes and why).
name: point_random-anywhere
system: point
base: example1
description: >
  Both objects start anywhere in a 56 x 40 box around the targets (every sample admissible),
  nearly at rest, with the default tier's jittered targets.
t_final: 40.0                              # as the default tier (one MDP with it)
control_bound: [15.0, 15.0, 15.0, 15.0]    # as the default tier
frame_skip: 5                              # as the default tier
sample:
  parameters:          # the default tier's
    p1: {low: [10.0, -2.0], high: [14.0, 2.0]}
    p2: {low: [-14.0, -2.0], high: [-10.0, 2.0]}
  initial_state:       # x1, x2, x3, x4, y1, y2, y3, y4 (positions x1, x3; velocities x2, x4)
    low:  [-28.0, -1.0, -20.0, -1.0, -28.0, -1.0, -20.0, -1.0]
    high: [ 28.0,  1.0,  20.0,  1.0,  28.0,  1.0,  20.0,  1.0]
max_tries: 1000
