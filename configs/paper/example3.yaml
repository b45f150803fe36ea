# Example 3 of Vanualailai, Ha & Nakagiri (1998), Table 3 (the model: docs/models.md#arms).
name: example3
system: arm
description: >
  Two revolute-prismatic arms swap sides around each other's links; collision avoidance with no
  effort at smooth or fast paths (paper Fig. 10).
t_final: 30.0
dt: 0.01
# 'Reaches its target' = gripper within 0.001 m (1 % of rp) of the centre; this reproduces the
# paper's 29.4 (entering the 0.1 m disk happens near t = 12), see
# docs/corrections.md#arrival-tolerance.
arrival_tolerance: 0.001
initial_state: [3.9269908169872414, 0.1, 1.8, 0.1, 0.7853981633974483, 0.1, 1.8, 0.1]  # 5pi/4, pi/4
parameters:
  p1: [0.0, 0.6]
  p2: [0.0, -0.6]
  rp1: 0.1
  rp2: 0.1
  b1: [-1.5, 0.0]
  b2: [1.5, 0.0]
  r1: 1.0
  r2: 1.0
  eps1: 0.01
  eps2: 0.01
  m1: 7.0
  m2: 1.0
  m3: 7.0
  m4: 1.0
  beta1: [1.0, 0.001, 1.0, 1.0, 1.0, 1.0]   # b11 .. b16
  beta2: [1.0, 0.001, 1.0, 1.0, 1.0, 1.0]   # b21 .. b26
  convergence: [60.0, 60.0, 60.0, 60.0]     # rho1 gamma2, rho1 gamma4, rho2 gamma2, rho2 gamma4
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
  arrival_time: [29.4, 29.4]
  figures: [10]
