# CrossQ from scratch (SBX's JAX implementation, the 'sbx' extra) on the points' training starts:
# `findpath train --algo sbx-crossq --conf-file configs/hyperparams/sbx-crossq_fast.yml`. One
# gradient step per transition (8 envs, train_freq 1, gradient_steps 8), [256, 256] networks,
# trained on `random-plus-anywhere` (half default-tier episodes, half starts anywhere in the arena
# nearly at rest; train_env_kwargs) and selected and scored on the run's tier, as
# configs/hyperparams/ppo_fast.yml trains PPO. One seed of these settings
# (results/offpolicy_zoo/README.md, "With the training starts"): no success to about 200k
# transitions, 92 % on the default tier's EvalCallback at 460k, its best model 92.6 % on the 500
# held-out episodes; SAC and TD3 at the same update rate had none in 50-60k. Not yet run for
# five seeds.
FindPath2Point-v0:
  n_timesteps: 700000
  policy: MlpPolicy
  n_envs: 8
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 8
  learning_rate: 1.0e-3
  gamma: 0.99
  policy_delay: 3
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[256, 256])"
  train_env_kwargs: {scenario: random-plus-anywhere}
