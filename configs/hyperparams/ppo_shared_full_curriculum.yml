# The second stage of a curriculum over N: each seed of ppo_shared_full.yml (one residual policy
# shared by every object, at the full control bound, trained on 3 and 4 objects) continues on
# scenes of 6 and 8 objects, the counts whose ring deadlocks trap the expert in 79 % and 97 % of
# the episodes and where the first stage succeeds in 44 % and 19 %
# (results/shared_policy_full/shared_policy_across_n.md). Trained on 6 and 8 objects from the
# expert instead, one seed stayed near it (docs/research/better-than-the-expert.md).
# `init_policy` names the first stage's model of the run's own seed (its policy weights and
# exploration std; the value function starts afresh behind the critic warm-up). 4 scenes of each
# N, 56 rows per env step as the first stage's 8 + 8 scenes of 3 and 4, so 1.5M rows are 27k env
# steps, 214k scene decisions. Everything else, and why, as ppo_shared_full.yml.
FindPathNPoint-v0:
  n_timesteps: 1500000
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
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  env_kwargs:
    num_objects: 6
residual:
  FindPathNPoint-v0:
    residual_scale: 1.0       # action = expert + bound * residual (then clipped)
    critic_warmup: 28672      # value function only for the first 2 rollouts (14336 rows each)
    init_policy: results/shared_policy_full/seeds/seed{seed}/best_model.zip
    shared_policy:
      objects: [6, 8]
