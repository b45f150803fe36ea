# ppo_shared.yml (one residual policy shared by every object, agents/shared_policy.py) trained on
# scenes of 4, 5 and 6 objects instead of 3 and 4: 6 scenes of each, 90 rows per env step, so 2M
# rows are 22k env steps, 400k scene decisions. Everything else, and why, as ppo_shared.yml.
FindPathNPoint-v0:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 6
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  normalize: "dict(norm_obs=False, norm_reward=True)"
  # exploration std 0.37 (log-std -1): with ppo.yml's residual 0.14 a probe of 700k steps stayed
  # on the expert (N = 4: 73.7 % against its 72.0 %), as the arm's steering residual did
  # (ppo_steered.yml)
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  env_kwargs:
    num_objects: 4
residual:
  FindPathNPoint-v0:
    residual_scale: 0.3       # action = expert + 0.3 * bound * residual (then clipped)
    critic_warmup: 46080      # value function only for the first 2 rollouts (23040 rows each)
    shared_policy:
      objects: [4, 5, 6]
