algo: td3
env: FindPath2Point-v0
scenario: random
seed: 0
residual: false
n_envs: 1
n_timesteps: 50000
eval_freq: 5000
eval_episodes: 50
save_freq: 25000
device: cpu
hyperparams:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 1
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  learning_rate: 0.001
  gamma: 0.99
  tau: 0.005
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  normalize: dict(norm_obs=True, norm_reward=False)
  policy_kwargs: dict(net_arch=[256, 256])
command: findpath benchmark trial td3 FindPath2Point-v0 random seed 0
