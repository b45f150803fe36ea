# The point tiers together, for FindPath2Point-v0: each episode is a default-tier episode
# (point_random.yaml) or a hard-tier one (point_random-hard.yaml), with equal weight. The two are
# one MDP (the same final time, bound, decision interval and safety geometry; the loader checks);
# they differ in their starts, targets and avoidance radius (rap 6 and 16), which the observation
# does not carry but the targets' layout tells apart (side by side on the hard tier, facing each
# other on the default one). A policy trained here is scored on each tier
# (findpath benchmark --score-tiers random,random-hard).
name: point_random-mix
system: point
description: >
  Half default-tier episodes (the objects pass each other, as in Example 1), half hard-tier ones
  (crossing starts below side-by-side targets, where the expert deadlocks in half the episodes).
mixture:
  - {tier: random, weight: 1}
  - {tier: random-hard, weight: 1}
