# ppo_fast.yml with --hyperparams policy_kwargs=dict(net_arch=[64, 64], log_std_init=-1.0, ortho_init=True)
FindPath2Point-v0:
  n_timesteps: 800000
  policy: MlpPolicy
  n_envs: 32
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.01
  normalize: dict(norm_obs=True, norm_reward=True)
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0, ortho_init=True)
FindPath2Arm-v0:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 32
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.01
  normalize: dict(norm_obs=True, norm_reward=True)
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0, ortho_init=True)
