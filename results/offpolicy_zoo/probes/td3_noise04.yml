# probe: td3_zoo.yml with Gaussian action noise 0.4 (about PPO's exploration std 0.37 = exp(-1))
# TD3 from scratch at the settings rl-baselines3-zoo uses for comparable continuous-control tasks
# (its Pendulum-v1 / LunarLanderContinuous blocks, with SAC's [256, 256] networks): one gradient
# step of 256 samples per transition (one env, train_freq 1, gradient_steps 1), learning rate
# 1e-3, tau 0.005, policy delay 2, Gaussian action noise 0.1, 5000 uniform random steps first.
# Observations normalised (VecNormalize), rewards not (off-policy).
# `findpath benchmark --conf-file configs/hyperparams/td3_zoo.yml --algos td3 ...` (README, RL
# baselines); the packaged td3.yml keeps the cheaper [64, 64] / 1-in-8 setting of earlier rows.
FindPath2Point-v0: &point
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 1
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  learning_rate: 1.0e-3
  gamma: 0.99
  tau: 0.005
  policy_delay: 2
  noise_type: normal
  noise_std: 0.4
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[256, 256])"
FindPath2Arm-v0:
  <<: *point
