# The example's arrangement with jittered targets and starts (every sample admissible).
name: kinematic_random
system: kinematic
base: kinematic_example.yaml
frame_skip: 5
sample:
  parameters:
    p1: {low: [10.0, -2.0], high: [14.0, 2.0]}
    p2: {low: [-14.0, -2.0], high: [-10.0, 2.0]}
  initial_state:
    low:  [-28.0, -5.0, 22.0, -5.0]
    high: [-22.0,  5.0, 28.0,  5.0]
