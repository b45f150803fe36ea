# ppo_shared_full.yml (one residual policy shared by every object, at the full control bound)
# trained on scenes of 3, 4, 6 and 8 objects at once: the few objects teach the veer (the expert
# succeeds there often enough to compare against), the ring deadlocks of 6 and 8 objects (the
# expert trapped in 79 % and 97 % of the episodes) make it hold there. Trained on 6 and 8 objects
# alone (4 scenes of each, 1.5M rows, one seed) it stayed near the expert: 27 % success at N = 6
# and 3 % at N = 8 (docs/research/better-than-the-expert.md). 4 scenes of each N, 84 rows per
# env step, so 2.5M rows are 30k env steps, 119k scene decisions. Everything else, and why, as
# ppo_shared_full.yml.
FindPathNPoint-v0:
  n_timesteps: 2500000
  policy: MlpPolicy
  n_envs: 4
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
    residual_scale: 1.0       # action = expert + bound * residual (then clipped)
    critic_warmup: 43008      # value function only for the first 2 rollouts (21504 rows each)
    shared_policy:
      objects: [3, 4, 6, 8]
