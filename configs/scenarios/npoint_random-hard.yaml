# The hard tier of FindPathNPoint-v0 (scenario="random-hard"): overrides of npoint_random.yaml,
# whose other keys it keeps (docs/npoint.md#the-hard-tier). As the two-point hard tier enlarges
# the avoidance radius rap (Example 1: 6; point_random-hard: 16), this one doubles it: every
# object's moving antitarget is a disc of radius 12, so the objects crossing the ring's centre
# block each other's way for longer and the expert stalls or runs out of time more often. On the
# ring two objects still pass each other easily: from N = 3 on it is harder than the default tier
# (the expert's rates: results/expert_npoint_random-hard.md).
name: npoint_random-hard
description: >
  The default N-point distribution with the avoidance radius doubled (12): from N = 3 on the
  expert stalls or times out in more episodes than on the default tier.
avoidance_radius: 12.0
