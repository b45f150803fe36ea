algo: ppo
env: FindPathNPoint-v0
scenario: random
seed: 4
residual: true
n_envs: 4
n_timesteps: 1500000
eval_freq: 20000
eval_episodes: 224
save_freq: 50000
device: cpu
hyperparams:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 4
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
    num_objects: 6
  residual_scale: 1.0
  critic_warmup: 28672
  init_policy: results/shared_policy_full/seeds/seed{seed}/best_model.zip
  shared_policy:
    objects:
    - 6
    - 8
command: findpath benchmark trial residual-ppo FindPathNPoint-v0 random seed 4
