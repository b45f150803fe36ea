# Random scenarios of N point masses (N = 2..8), the N-object generalisation of Example 1 and of
# the point_random tier (docs/npoint.md#random-scenarios-for-every-n). Loaded by
# findpath_env.npoint_scenarios.load_npoint_distribution(num_objects, overrides); N is not in
# this file, one file serves every N. The per-object fields take one number for every object or
# a list of N numbers (convergence: one pair or N pairs).
name: npoint_random
description: >
  Targets on a ring, each object starting beyond the target opposite its own, so that this
  target blocks its straight path (for N = 2: Example 1 with the point_random tier's jitter).
dt: 0.03                 # RK4 step, Example 1's
t_final: 40.0            # as the point_random tier
frame_skip: 5            # decision interval (RK4 steps), as the point tiers'; held over
                         # 10 steps the expert enters targets in 33-53 % of the episodes for N >= 4
                         # (docs/npoint.md#the-decision-interval)
control_bound: 15.0      # |u| bound per component, as the point_random tier
object_radius: 0.5       # real geometry: objects are discs of this radius (Example 1's safety)
success_tolerance: 1.4   # FindPath2Point-v0's success: every object this close to its centre ...
success_speed: 1.0       # ... and slower than this
# per object (Example 1, Table 1): rp_i, rap_i, bT_ij and bO_ij (the same for every j), a_i
target_radius: 6.0
avoidance_radius: 6.0
beta_target: 5.0
beta_object: 5.0
convergence: [5.0, 5.0]
# geometry: ring radius R_N = max(ring_radius_min, (rp + lane / 2) / sin(pi / N)), rp the largest
# target radius, so that neighbouring targets are at least `lane` apart; starts `start_distance`
# beyond the blocking target; arena R_N + arena_margin from the targets' centroid (45 for N = 2)
ring_radius_min: 12.0
lane: 4.0
start_distance: 13.0
arena_margin: 33.0
# uniform jitter (half-widths): target centres in a box; starts and initial velocities along and
# across the nominal path (for N = 2 the point_random tier's boxes)
target_jitter: 2.0
start_jitter: [3.0, 4.0]
velocity_jitter: [1.0, 5.0]
max_tries: 1000          # redraw rounds before an error
