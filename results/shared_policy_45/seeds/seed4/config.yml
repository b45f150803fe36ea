algo: ppo
env: FindPathNPoint-v0
scenario: random
seed: 4
residual: true
n_envs: 8
n_timesteps: 2000000
eval_freq: 20000
eval_episodes: 288
save_freq: 50000
device: cpu
hyperparams:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  normalize: dict(norm_obs=False, norm_reward=True)
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0)
  env_kwargs:
    num_objects: 4
  residual_scale: 0.3
  critic_warmup: 36864
  shared_policy:
    objects:
    - 4
    - 5
command: findpath benchmark trial residual-ppo FindPathNPoint-v0 random seed 4
