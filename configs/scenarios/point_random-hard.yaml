# The hard tier of FindPath2Point-v0: a crossing geometry where the Liapunov expert deadlocks.
# The targets sit side by side, p1 on the left and p2 on the right; the objects start below them,
# crossed (object 1 on the right, object 2 on the left), and the avoidance radius rap is 16
# (Example 1: 6). Each object stalls below the other's target, where the way through is a notch
# between the other object's avoidance disk and the other's target; the two deadlock, creeping at
# about 0.1 per time unit, about 20 from their targets (traps by agents.metrics' definition) or run
# out of time (timeouts). Every draw keeps |p1 - p2| >= rap, so every goal is reachable.
# Success falls with the targets' separation and when the starts are mirror-symmetric.
# The expert's measured rates: docs/environments.md (the difficulty tiers) and results/expert_tiers.md.
name: point_random-hard
system: point
base: example1
description: >
  Crossing starts below two side-by-side targets with a large avoidance radius: the objects must
  pass through the notch between the other's target and the other object; the expert deadlocks
  there in about half the episodes.
t_final: 40.0
control_bound: [15.0, 15.0, 15.0, 15.0]   # as the default tier (point_random.yaml)
# The decision interval, by measurement: the held expert keeps its closed-loop success with no
# violations up to 5 (54.6 %; 54.2 % at 1), and loses it at 8 (48.4 %) and 10 (37 %, 13 % entering
# the other's target): the notch needs finer control than the default tier
# (results/expert_frame_skip_FindPath2Point-v0_random-hard.md): 267 decisions per episode.
frame_skip: 5
parameters:
  rap1: 16.0
  rap2: 16.0
sample:
  parameters:
    p1: {low: [-12.0, 8.0], high: [-8.0, 12.0]}
    p2: {low: [8.0, 8.0], high: [12.0, 12.0]}
  initial_state:       # x1, x2, x3, x4, y1, y2, y3, y4
    low:  [15.0, -1.0, -10.0, -1.0, -25.0, -1.0, -10.0, -1.0]
    high: [25.0,  1.0,   0.0,  1.0, -15.0,  1.0,   0.0,  1.0]
max_tries: 1000
