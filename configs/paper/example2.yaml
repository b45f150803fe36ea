# Example 2 of Vanualailai, Ha & Nakagiri (1998), Table 2 (docs/findings.md#example-2-above); the
# rest as Example 1.
name: example2
system: point
description: >
  As Example 1, with object 2 converging faster and larger beta2, meant to send object 1
  'below' its obstacles (paper Fig. 6). The RK4 step is not stated in the paper: 0.03 as Example 1.
t_final: 100.0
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
  beta2: [20.0, 20.0]        # b21, b22
  convergence: [20.0, 20.0, 10.0, 10.0]   # rho1 gamma2, rho1 gamma4, rho2 gamma2, rho2 gamma4
# |u1|, |u2|, |v1|, |v2| bounds of the environments' action scaling: the expert peaks at
# 24.6 / 25 / 34.6 / 25 here and 100 on Example 2 (u2 = -20 x4 at t = 0), so 150 never clips it on the paper examples.
control_bound: [150.0, 150.0, 150.0, 150.0]
safety:
  object_radius: 0.5
paper:
  arrival_time: [null, null]   # not reported; the paper says object 1 passes "below" its obstacles
  figures: [6]
