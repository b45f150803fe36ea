# One env step is one decision (frame_skip RK4 steps: 267 decisions per point episode, 600 per
# arm episode), so gamma 0.99 spans a point episode; the env's shaping is an undiscounted potential
# difference whatever gamma is (findpath_env/envs/task.py), so nothing is passed to the env.
# TD3 sized like sac.yml: [64, 64], 4 sub-envs, 4 gradient steps per 32 transitions, Gaussian
# action noise 0.1 (residual: 0.05 of the residual range), policy delay 2. Measured ~1700-2800 env
# steps/s here: 200k steps ~ 110 s per run including EvalCallback.
FindPath2Point-v0: &point
  n_timesteps: 200000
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
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[64, 64])"
FindPath2Arm-v0:
  <<: *point
# `findpath train --residual`: these keys override the env's block above. rl-baselines3-zoo
# reads only the block named by its --env (ExperimentManager.read_hyperparameters), so it never
# sees this one, and `python -m rl_zoo3.train --conf-file` runs on this file unchanged.
residual:
  FindPath2Point-v0: &residual
    n_timesteps: 100000     # 5 seeds at 100 % held-out within it on the points (results/benchmark.md)
    # a cost on the residual (not on the expert's control: task.py) keeps the actor's mean near 0;
    # with the env's 0.01 both collapsed within 30-60k steps (agents/residual.py)
    env_kwargs: {reward: {control_cost: 0.1}}
    residual_scale: 0.3
    learning_starts: 0
    critic_warmup: 20000      # critic only for the first 20k steps: with 5000, two of five point
                              # seeds were at 18 % and 34 % at 10k steps (docs/research/default-tiers.md)
    noise_std: 0.05
  FindPath2Arm-v0:
    <<: *residual
