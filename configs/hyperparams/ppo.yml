# PPO on the findpath envs (rl-baselines3-zoo layout: one block per env id; the top-level
# `residual:` block overrides keys under `findpath train --residual`). Sized for a 2-core CPU with
# one torch thread:
# [64, 64] networks, 8 sub-envs of the native vector env, 2048-step rollouts (256 per sub-env),
# 5 epochs of 256-sample minibatches. One env step is one decision (frame_skip RK4 steps: 267
# decisions per point episode, 600 per arm episode), so gamma 0.99 (points) / 0.995 (arms) spans
# the episode; the env's shaping is an undiscounted potential difference whatever gamma is
# (findpath_env/envs/task.py), so nothing is passed to the env.
FindPath2Point-v0: &point
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  # an entropy bonus keeps exploring through the early hover plateau (a policy that only brakes
  # avoids every violation): without it the exploration std fell from 0.37 to 0.12 by 400k steps
  # and one of three seeds escaped only at 1.4M (34 % success at 1.5M); with 0.01 all three
  # reached 100 % by 0.4-0.75M steps (results/benchmark.md; without it: results/ablation_ent0/, a 3-seed probe)
  ent_coef: 0.01
  normalize: "dict(norm_obs=True, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
FindPath2Arm-v0:
  <<: *point
  gamma: 0.995
# N point masses: the two point masses' settings (the same arena, bound and reward); the number
# of objects is an env option (2..8): `--hyperparams env_kwargs="{num_objects: 3}"` changes it
FindPathNPoint-v0:
  <<: *point
  gamma: 0.99
  env_kwargs:
    num_objects: 4
# `findpath train --residual`: these keys override the env's block above. rl-baselines3-zoo
# reads only the block named by its --env (ExperimentManager.read_hyperparameters), so it never
# sees this one, and `python -m rl_zoo3.train --conf-file` runs on this file unchanged.
residual:
  FindPath2Point-v0: &residual
    n_timesteps: 500000       # the hard point tier: every seed past 90 % by 175k (results/residual_hard)
    residual_scale: 0.3       # action = expert + 0.3 * bound * residual (then clipped)
    critic_warmup: 8192       # value function only for the first 4 rollouts
    ent_coef: 0.0             # the residual starts at the expert: no exploration bonus needed
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"   # exploration std 0.14 of 0.3 B
  FindPath2Arm-v0:
    <<: *residual
  FindPathNPoint-v0:
    <<: *residual
