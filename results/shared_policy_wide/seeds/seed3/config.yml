algo: ppo
env: FindPathNPoint-v0
scenario: null
seed: 3
residual: true
n_envs: 6
n_timesteps: 2000000
eval_freq: 20000
eval_episodes: 270
save_freq: 50000
device: cpu
hyperparams:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 6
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
  critic_warmup: 46080
  shared_policy:
    objects:
    - 4
    - 5
    - 6
command: findpath train --algo ppo --residual --env FindPathNPoint-v0 --conf-file
  configs/hyperparams/ppo_shared_wide.yml --seed 3 --eval-freq 20000 --eval-episodes
  270 --save-freq 50000 --no-progress-bar --out runs/shared_wide/residual-ppo/FindPathNPoint-v0/random/seed3
