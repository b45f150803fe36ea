# Example 1 of Vanualailai, Ha & Nakagiri (1998), Table 1 (the model: docs/models.md#point-masses).
name: example1
system: point
description: >
  Two point masses; each one's shortest path to its target is blocked by the other's target,
  and the parameters force them to approach each other (paper Fig. 3-5).
t_final: 30.0
dt: 0.03
# The paper never defines 'reaches its target'. Within 1.4 of the centre reproduces its 22.6 / 24.6
# (rp = 6; the objects never come within 1 % of rp in [0, 30]), see
# docs/corrections.md#arrival-tolerance.
arrival_tolerance: 1.4
initial_state: [-25.0, 1.0, 0.0, 5.0, 25.0, 1.0, 0.0, 5.0]
parameters:
  p1: [12.0, 0.0]
  p2: [-12.0, 0.0]
  rp1: 6.0
  rp2: 6.0
  rap1: 6.0
  rap2: 6.0
  beta1: [5.0, 5.0]          # b11, b12
  beta2: [5.0, 5.0]          # b21, b22
  convergence: [5.0, 5.0, 5.0, 5.0]   # rho1 gamma2, rho1 gamma4, rho2 gamma2, rho2 gamma4
# |u1|, |u2|, |v1|, |v2| bounds of the environments' action scaling: the expert peaks at
# 24.6 / 25 / 34.6 / 25 here and 100 on Example 2 (u2 = -20 x4 at t = 0), so 150 never clips it on the paper examples.
control_bound: [150.0, 150.0, 150.0, 150.0]
safety:
  object_radius: 0.5
paper:
  arrival_time: [22.6, 24.6]
  figures: [3, 4, 5]
