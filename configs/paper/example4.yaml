# Example 4 of Vanualailai, Ha & Nakagiri (1998), Table 4 with the corrections of
# docs/corrections.md#typos (target row (p1c1, p1c2); robot 2's row b21 = b22 = b23 = 2.0).
name: example4
system: arm
description: >
  Each arm's shortest path to its target is blocked by the other arm's base; the parameters
  redirect them around it (paper Fig. 11).
t_final: 50.0
dt: 0.017
# 'Reaches its target' = gripper within 0.001 m (1 % of rp) of the centre; this reproduces the
# paper's 36.3 (robot 1; robot 2 lands at 46.83 against the paper's 46.9), see
# docs/corrections.md#arrival-tolerance.
arrival_tolerance: 0.001
initial_state: [4.0, -0.2, 1.5, -0.1, 2.0, 0.1, 1.3, 0.1]
parameters:
  p1: [0.0, 0.6]
  p2: [0.0, -0.6]
  rp1: 0.1
  rp2: 0.1
  b1: [-1.0, 0.0]
  b2: [1.0, 0.0]
  r1: 1.0
  r2: 1.0
  eps1: 0.01
  eps2: 0.01
  m1: 7.0
  m2: 1.0
  m3: 7.0
  m4: 1.0
  beta1: [5.0, 5.0, 5.0, 0.05, 1.0, 0.05]   # b11 .. b16
  beta2: [2.0, 2.0, 2.0, 0.01, 0.05, 0.01]   # b21 .. b26
  convergence: [40.0, 40.0, 30.0, 30.0]     # rho1 gamma2, rho1 gamma4, rho2 gamma2, rho2 gamma4
  link_centre: paper        # printed (x3 - r1)/2; 'link' = (x3 + r1)/2 covers the real link
  saturation: true          # the paper's trajectory control scheme: |accelerations| <= accel_limit
  accel_limit: 1.0
  max_angular_speed: 1.0    # |x2| < 1 rad/s
  min_extension: 1.0        # 1 < x3 < 2 m
  max_extension: 2.0
  max_linear_speed: 1.0     # |x4| < 1 m/s
# |torque|, |force| bounds: with |accelerations| <= 1 inside the joint and speed limits the expert
# needs |u1| <= m1 r1^2 + m2 x3^2 + 2 m2 |x2 x3 x4| <= 15 and |u2| <= m2 (1 + x2^2 x3) <= 3.
control_bound: [15.0, 3.0, 15.0, 3.0]
safety:
  link_radius: 0.01
paper:
  arrival_time: [36.3, 46.9]
  figures: [11]
