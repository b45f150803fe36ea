# Discount 0.999, not 0.99: an episode is 700-3000 env steps (one RK4 step each), so with 0.99 the
# success bonus is worth 0.99^700 ~ 1e-3 of its value and the shaping term (1 - gamma) log(1 + L)
# pays ~0.04 per step for *staying* at high L, more than descending L earns (PPO with 0.99 learnt
# to dawdle: undiscounted return 170 vs the expert's 48, no success in 300k steps).
# A2C (not part of the benchmark sweep; kept for `findpath train --algo a2c`). [64, 64], 8 sub-envs
# of the native vector env, 16-step rollouts, RMSprop as in SB3's defaults.
FindPath2Point-v0: &point
  n_timesteps: 200000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 16
  gamma: 0.999             # see the note at the top
  gae_lambda: 0.95
  learning_rate: 7.0e-4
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
    residual_scale: 0.3
    critic_warmup: 8192
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"
  FindPath2Arm-v0:
    <<: *residual
