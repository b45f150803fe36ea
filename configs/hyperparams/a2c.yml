# One env step is one decision (frame_skip RK4 steps: 267 decisions per point episode, 600 per
# arm episode), so gamma 0.99 spans a point episode; the env's shaping is an undiscounted potential
# difference whatever gamma is (findpath_env/envs/task.py), so nothing is passed to the env.
# A2C (not part of the benchmark sweep; kept for `findpath train --algo a2c`). [64, 64], 8 sub-envs
# of the native vector env, 16-step rollouts, RMSprop as in SB3's defaults.
FindPath2Point-v0: &point
  n_timesteps: 200000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 16
  gamma: 0.99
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
