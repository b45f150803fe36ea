# The default tier (point_random.yaml) in half the episodes and starts anywhere in the arena
# (point_random-anywhere.yaml) in the other half, for FindPath2Point-v0: the training start
# distribution of PPO from scratch in configs/hyperparams/ppo_fast.yml (its `train_env_kwargs`),
# which is selected and scored on the default tier. On the default tier alone a learner's
# exploration ends in violations (its initial speeds of up to 5 carry it out of the arena or into
# the other's target) or, once it has learnt to brake, in standing still: no success, so nothing
# to learn the way round from. Half the default tier's episodes keep its fast, blocked starts in
# training. Measured: docs/research/time-to-a-good-policy.md.
name: point_random-plus-anywhere
system: point
description: >
  Half default-tier episodes, half starts anywhere in the arena nearly at rest (same targets):
  a training distribution for learning from scratch, not a benchmark tier.
mixture:
  - {tier: random, weight: 1}
  - {tier: random-anywhere, weight: 1}
