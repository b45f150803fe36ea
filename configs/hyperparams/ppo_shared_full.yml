# ppo_shared.yml (one residual policy shared by every object, agents/shared_policy.py, trained on
# scenes of 3 and 4 objects) with the residual at the full control bound instead of 0.3 of it:
# action = clip(expert + bound * residual, -bound, bound). A fixed rule measured the headroom
# (docs/research/better-than-the-expert.md, "The residual's authority"): every object turning
# left of the way to its target at the full bound while more than 15 from it succeeds in every
# one of 200 episodes at each N = 2..8, with no violation, where the same rule at 0.3 of the bound
# leaves 57 % traps at N = 6. Everything else, and why, as ppo_shared.yml.
FindPathNPoint-v0:
  n_timesteps: 1500000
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
  # exploration std 0.37 (log-std -1): with ppo.yml's residual 0.14 a probe of 700k steps stayed
  # on the expert (N = 4: 73.7 % against its 72.0 %), as the arm's steering residual did
  # (ppo_steered.yml)
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  env_kwargs:
    num_objects: 4
residual:
  FindPathNPoint-v0:
    residual_scale: 1.0       # action = expert + bound * residual (then clipped)
    critic_warmup: 28672      # value function only for the first 2 rollouts (14336 rows each)
    shared_policy:
      objects: [3, 4]
