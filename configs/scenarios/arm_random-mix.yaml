# The arm tiers together, for FindPath2Arm-v0: each episode is a default-tier episode
# (arm_random.yaml) or a hard-tier one (arm_random-hard.yaml), with equal weight. The two are one
# MDP (the same final time, bounds, decision interval and geometry; the loader checks) and differ
# only in their starts and targets. A policy trained here is scored on each tier
# (findpath benchmark --score-tiers random,random-hard).
name: arm_random-mix
system: arm
description: >
  Half default-tier episodes (Example 3's crossing, jittered), half hard-tier ones (where the
  expert is trapped in half the episodes).
mixture:
  - {tier: random, weight: 1}
  - {tier: random-hard, weight: 1}
