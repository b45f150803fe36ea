# ppo_shared.yml (one residual policy shared by every object, agents/shared_policy.py) trained on
# scenes of 4 and 5 objects instead of 3 and 4, the counts where the expert first falls behind
# (72 % and 69 %): 8 scenes of each, 72 rows per env step, so 2M rows are 28k env steps, 500k
# scene decisions. Everything else, and why, as ppo_shared.yml.
FindPathNPoint-v0:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  normalize: "dict(norm_obs=False, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  env_kwargs:
    num_objects: 4
residual:
  FindPathNPoint-v0:
    residual_scale: 0.3       # action = expert + 0.3 * bound * residual (then clipped)
    critic_warmup: 36864      # value function only for the first 2 rollouts (18432 rows each)
    shared_policy:
      objects: [4, 5]
