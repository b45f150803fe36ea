# SAC from scratch at the settings SB3 and rl-baselines3-zoo use for comparable continuous-control
# tasks (SB3's defaults, as zoo's Pendulum-v1 and LunarLanderContinuous blocks): [256, 256]
# networks, one gradient step of 256 samples per transition (one env, train_freq 1,
# gradient_steps 1), learning rate 3e-4, tau 0.005, automatic entropy coefficient, 5000 uniform
# random steps first. Observations normalised (VecNormalize), rewards not (off-policy). ~100
# transitions/s with one torch thread on a 2-core CPU beside one other job (its progress bar over
# its first 5k learning transitions); about 21 ms of CPU per transition on the loaded machine
# (results/offpolicy_zoo/README.md). 50k transitions are 50k gradient steps of 256 samples
# (PPO reached 95 % on the points after 7-15k of 512).
# `findpath benchmark --conf-file configs/hyperparams/sac_zoo.yml --algos sac ...` (README, RL
# baselines); the packaged sac.yml keeps the cheaper [64, 64] / 1-in-8 setting of earlier rows.
FindPath2Point-v0: &point
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 1
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  learning_rate: 3.0e-4
  gamma: 0.99
  tau: 0.005
  ent_coef: auto
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[256, 256])"
FindPath2Arm-v0:
  <<: *point
