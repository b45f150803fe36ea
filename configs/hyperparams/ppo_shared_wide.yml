# ppo_shared.yml trained on scenes of 4, 5 and 6 objects instead of 3 and 4 (6 scenes of each: 90
# rows), for the larger N; 2M rows. The rest, and what it is, as ppo_shared.yml:
# One residual policy shared by every object of FindPathNPoint-v0 (agents/shared_policy.py): each
# object is one row of the rollout (its own view, the others as a padded set pooled by Deep Sets),
# every row of a scene gets the scene's reward. Trained on scenes of 3 and 4 objects at once
# (`n_envs` scenes of each: 8 x (3 + 4) = 56 rows); scored at every N = 2..8
# (benchmarks/shared_policy_across_n.py). Steps count rows: 56 per env step, so 1.5M steps are
# 27k env steps, 429k scene decisions. The rest as ppo.yml's residual block (residual on the
# expert, zero-initialised actor, no entropy bonus); observations are not normalised (the rows
# are scaled by fixed constants: the set's mask must stay 0/1), rewards are.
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
