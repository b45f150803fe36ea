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
# The action bound, by measurement (results/expert_bound_FindPath2Point-v0*.md, 500 episodes per
# value): on this tier the clipped, held expert keeps its success within one point down to 3
# (99.4 %; 95.8 % at 2.25); on the hard tier its failures stay traps and timeouts only from 7.5 up
# (at 4.5 it enters the other's target in 1.8 %, at 3 in 62 %). Both tiers use 15, twice that:
# PPO from scratch at 3 learnt nothing in 500k decisions (a std-0.37 action moves an object by
# almost nothing at that bound), at 15 it reached 100 % by 600k; 7.5 was not trained. 150, the
# paper examples' bound, is 10 times more than any tier needs.
control_bound: [15.0, 15.0, 15.0, 15.0]
# The decision interval, by measurement: the held expert keeps its success within one point of
# one RK4 step per decision up to 12 (100 % at 1..8, 99.6 % at 10 and 12, 90.4 % at 15;
# results/expert_frame_skip_FindPath2Point-v0.md). 5 (0.15 time units, 267 decisions per
# episode), the hard tier's, whose notch loses the expert's success above it: every tier of an
# env is one MDP (the same decision interval, bound and observation), so one policy can be
# trained on several and scored on each (point_random-mix.yaml).
frame_skip: 5
sample:
  parameters:          # only target centres can be sampled: the observation carries them
    p1: {low: [10.0, -2.0], high: [14.0, 2.0]}
    p2: {low: [-14.0, -2.0], high: [-10.0, 2.0]}
  initial_state:       # x1, x2, x3, x4, y1, y2, y3, y4 (positions x1, x3; velocities x2, x4)
    low:  [-28.0, -1.0, -4.0, -5.0, 22.0, -1.0, -4.0, -5.0]
    high: [-22.0,  1.0,  4.0,  5.0, 28.0,  1.0,  4.0,  5.0]
max_tries: 1000        # redraws per sample before giving up with an error
