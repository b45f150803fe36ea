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
# The action bound, chosen by measurement: the smallest of the measured grid at which the clipped
# expert, held over each tier's decision interval, keeps its success within one point on this tier
# (99.6 % at 15 against 99.4 % at the paper's 150; results/expert_bound_FindPath2Point-v0.md) and
# its failures on the hard tier stay traps and timeouts (at 3-11 it enters the other's target:
# results/expert_bound_FindPath2Point-v0_random-hard.md). The same bound on both tiers.
control_bound: [15.0, 15.0, 15.0, 15.0]
# The decision interval, chosen by measurement: the largest at which the held expert keeps its
# success within one point of one RK4 step per decision (99.3 % at 10, 100 % at 1..8;
# results/expert_frame_skip_FindPath2Point-v0.md): 134 decisions per episode.
frame_skip: 10
sample:
  parameters:          # only target centres can be sampled: the observation carries them
    p1: {low: [10.0, -2.0], high: [14.0, 2.0]}
    p2: {low: [-14.0, -2.0], high: [-10.0, 2.0]}
  initial_state:       # x1, x2, x3, x4, y1, y2, y3, y4 (positions x1, x3; velocities x2, x4)
    low:  [-28.0, -1.0, -4.0, -5.0, 22.0, -1.0, -4.0, -5.0]
    high: [-22.0,  1.0,  4.0,  5.0, 28.0,  1.0,  4.0,  5.0]
max_tries: 1000        # redraws per sample before giving up with an error
