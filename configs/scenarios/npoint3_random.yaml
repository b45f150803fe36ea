# Random scenarios of N point masses (N = 2..8) in space (docs/npoint3d.md): the 3-D counterpart
# of npoint_random.yaml, with the same radii, beta, damping, start distance, jitters, decision
# interval and arena margin, so that the two distributions differ only in the dimension. Loaded by
# findpath_env.npoint_scenarios.load_npoint_distribution(num_objects, overrides, dim=3).
name: npoint3_random
dim: 3
description: >
  Targets on a sphere (a Fibonacci lattice, neighbours at least `lane` apart), each object
  starting beyond the target across the sphere from its own, so that this target blocks its
  straight path. The across-path jitter of starts and velocities is a square across the path.
dt: 0.03                 # RK4 step, Example 1's
t_final: 40.0            # as the point_random tier
frame_skip: 5            # decision interval (RK4 steps), half the point_random tier's 10: held over
                         # 10 steps the expert enters targets in 33-53 % of the episodes for N >= 4
                         # (docs/npoint.md#the-decision-interval)
control_bound: 15.0      # |u| bound per component, as the point_random tier
object_radius: 0.5       # real geometry: objects are balls of this radius (Example 1's safety)
success_tolerance: 1.4   # FindPath2Point-v0's success: every object this close to its centre ...
success_speed: 1.0       # ... and slower than this
# per object (Example 1, Table 1): rp_i, rap_i, bT_ij and bO_ij (the same for every j), a_i
target_radius: 6.0
avoidance_radius: 6.0
beta_target: 5.0
beta_object: 5.0
convergence: [5.0, 5.0, 5.0]    # a_i, one per axis
# geometry: sphere radius R_N = max(ring_radius_min, (2 rp + lane) / d_N), d_N the smallest distance
# between the N unit lattice directions, rp the largest target radius, so that neighbouring targets
# are at least `lane` apart; starts `start_distance`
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
