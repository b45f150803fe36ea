# Two kinematic point masses in the arrangement of the paper's Example 1: each one's straight
# path to its target is blocked by the other's target, and the two must pass each other.
name: kinematic_example
system: kinematic
t_final: 40.0
dt: 0.01
arrival_tolerance: 1.4
initial_state: [-25.0, 3.0, 25.0, -3.0]
parameters:
  p1: [12.0, 0.0]
  p2: [-12.0, 0.0]
  rp1: 6.0
  rp2: 6.0
  rap1: 3.0
  rap2: 3.0
  beta1: [5.0, 5.0]
  beta2: [5.0, 5.0]
  gains: [0.3, 0.3]
control_bound: [15.0, 15.0, 15.0, 15.0]
safety:
  object_radius: 0.5
