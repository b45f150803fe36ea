# CrossQ (Bhatt et al., ICLR 2024; SBX's JAX implementation: `findpath train --algo sbx-crossq`,
# the 'sbx' extra): SAC without target networks, with batch renormalisation in actor and critic.
# Sized as configs/hyperparams/sac.yml for this 2-core CPU (4 sub-envs, one gradient step per 8
# transitions, [64, 64] networks), so the two compare on the same budget and networks; CrossQ's
# authors widen the critic (SBX's default qf [1024, 1024]) and take one gradient step per
# transition. policy_delay 3 is CrossQ's own default. Observations normalised (VecNormalize),
# rewards not (off-policy). The replay buffer is checkpointed for --resume.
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
  policy_delay: 3
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[64, 64])"
FindPath2Arm-v0:
  <<: *point
