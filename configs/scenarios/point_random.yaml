# Random two-point-mass scenarios around the paper's Example 1 (paper Table 1), for FindPath2Point-v0.
# Every parameter not sampled below (target radii, avoidance radii rap, beta, convergence), the
# RK4 step, the control bound, the arrival tolerance and the safety geometry come from `base`.
# Each sample is drawn uniformly from the boxes below and redrawn until it is admissible: outside
# every Liapunov antitarget (all V_k, W_k > 0) and clear on real geometry
# (docs/corrections.md#real-geometry).
name: point_random
system: point
base: example1
description: >
  Object 1 starts on the far side of object 2's target and object 2 on the far side of object 1's,
  as in Example 1, with jittered targets, positions and velocities: each object's straight path
  to its target is blocked by the other's target, and the two must pass each other.
t_final: 40.0          # Example 1 needs ~25 time units; the jittered starts need a little more
sample:
  parameters:          # only target centres can be sampled: the observation carries them
    p1: {low: [10.0, -2.0], high: [14.0, 2.0]}
    p2: {low: [-14.0, -2.0], high: [-10.0, 2.0]}
  initial_state:       # x1, x2, x3, x4, y1, y2, y3, y4 (positions x1, x3; velocities x2, x4)
    low:  [-28.0, -1.0, -4.0, -5.0, 22.0, -1.0, -4.0, -5.0]
    high: [-22.0,  1.0,  4.0,  5.0, 28.0,  1.0,  4.0,  5.0]
max_tries: 1000        # redraws per sample before giving up with an error
