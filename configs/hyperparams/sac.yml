# One env step is one decision (frame_skip RK4 steps: 267 decisions per point episode, 600 per
# arm episode), so gamma 0.99 spans a point episode; the env's shaping is an undiscounted potential
# difference whatever gamma is (findpath_env/envs/task.py), so nothing is passed to the env.
# SAC sized for a 2-core CPU: SB3's defaults ([256, 256], one gradient step per transition) run at
# ~35 env steps/s here. [64, 64] networks and one gradient step per 8 transitions
# (4 sub-envs x train_freq 8 = 32 transitions, then 4 gradient steps of 256 samples) run at
# ~1100-1400 env steps/s (measured with one torch and one numba thread): 150k steps ~ 135 s per
# run including EvalCallback. Observations normalised (VecNormalize), rewards not (off-policy).
# The replay buffer is checkpointed for --resume.
FindPath2Point-v0: &point
  n_timesteps: 150000
  policy: MlpPolicy
  n_envs: 4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  train_freq: 8
  gradient_steps: 4
  learning_rate: 1.0e-3
  gamma: 0.99
  tau: 0.01
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[64, 64])"
FindPath2Arm-v0:
  <<: *point
# `findpath train --residual`: these keys override the env's block above. rl-baselines3-zoo
# reads only the block named by its --env (ExperimentManager.read_hyperparameters), so it never
# sees this one, and `python -m rl_zoo3.train --conf-file` runs on this file unchanged.
residual:
  FindPath2Arm-v0: &residual
    n_timesteps: 100000     # 5 seeds at 100 % held-out within it on the points (results/benchmark.md)
    # a cost on the residual (not on the expert's control: task.py) keeps the actor's mean near 0;
    # with the env's 0.01 both collapsed within 30-60k steps (agents/residual.py)
    env_kwargs: {reward: {control_cost: 0.1}}
    residual_scale: 0.3
    learning_starts: 0        # no uniform-random warm-up: start at the expert (+ actor noise)
    critic_warmup: 5000       # critic only for the first 5000 steps
  FindPath2Point-v0:
    <<: *residual
    # SB3's entropy coefficient starts at 1.0, large against the shaped reward per step: one of
    # five point seeds fell to 78 % once; from 0.01 none fell below 98 % after the first
    # evaluation (results/residual_explore/README.md). The arms' default tier never fell more
    # than 4 points with 1.0, and keeps it.
    ent_coef: auto_0.01
