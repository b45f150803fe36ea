# Discount 0.999, not 0.99: an episode is 700-3000 env steps (one RK4 step each), so with 0.99 the
# success bonus is worth 0.99^700 ~ 1e-3 of its value and the shaping term (1 - gamma) log(1 + L)
# pays ~0.04 per step for *staying* at high L, more than descending L earns (PPO with 0.99 learnt
# to dawdle: undiscounted return 170 vs the expert's 48, no success in 300k steps).
# PPO on the findpath envs (rl-baselines3-zoo layout: one block per env id; the top-level
# `residual:` block overrides keys under `findpath train --residual`). Sized for a 2-core CPU with one torch thread:
# [64, 64] networks, 8 sub-envs of the native vector env, 2048-step rollouts (256 per sub-env),
# 5 epochs of 256-sample minibatches: ~5500-9000 env steps/s measured here (the env and its SB3
# adapter ~10 % of that, benchmarks/rl_env_overhead.py), 500k steps ~ 90 s per run including
# EvalCallback. Episodes are long (one RK4 step per env step: 1333 steps for
# the points, 3000 for the arms), so 500k steps are only ~170 arm or ~400 point episodes per run: see
# results/benchmark.md for what that achieves. 
FindPath2Point-v0: &point
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.999             # see the note at the top
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  normalize: "dict(norm_obs=True, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
FindPath2Arm-v0:
  <<: *point
# `findpath train --residual`: these keys override the env's block above. rl-baselines3-zoo
# reads only the block named by its --env (ExperimentManager.read_hyperparameters), so it never
# sees this one, and `python -m rl_zoo3.train --conf-file` runs on this file unchanged.
residual:
  FindPath2Point-v0: &residual
    residual_scale: 0.3       # action = expert + 0.3 * bound * residual (then clipped)
    critic_warmup: 8192       # value function only for the first 4 rollouts
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"   # exploration std 0.14 of 0.3 B
  FindPath2Arm-v0:
    <<: *residual
