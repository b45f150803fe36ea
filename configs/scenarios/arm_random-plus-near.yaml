# The default tier (arm_random.yaml) in half the episodes and starts near the targets
# (arm_random-near.yaml) in the other half, for FindPath2Arm-v0: the training start distribution
# of PPO from scratch in configs/hyperparams/ppo_fast.yml (its `train_env_kwargs`), which is
# selected and scored on the default tier. On the default tier alone one PPO seed in five never
# had a success to learn from (1.5M decisions, every evaluation at 0 %); half the episodes near
# the targets give every seed its first successes early. Measured:
# docs/research/time-to-a-good-policy.md.
name: arm_random-plus-near
system: arm
description: >
  Half default-tier episodes, half starts near the targets (same targets): a training
  distribution for learning from scratch, not a benchmark tier.
mixture:
  - {tier: random, weight: 1}
  - {tier: random-near, weight: 1}
