# Residual PPO that steers the Liapunov law on the arm hard tier (docs/research/arm-hard-tier.md,
# docs/models.md): `findpath benchmark --conf-file configs/hyperparams/ppo_steered.yml --algos
# residual-ppo --envs FindPath2Arm-v0 --tiers random-hard` (results/steer_arm_hard/README.md).
# The env block is ppo.yml's arm block; only the residual block differs from ppo.yml's.
FindPath2Arm-v0:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 8
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.01
  normalize: "dict(norm_obs=True, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
residual:
  FindPath2Arm-v0:
    n_timesteps: 400000
    # the residual is added to the accelerations the law demands, before its speed barriers
    # (eqs. 8-11) and the saturation: the arm keeps its own limits however hard it pushes
    env_kwargs:
      residual_space: acceleration
    residual_scale: 10        # a push of up to 10 x the control bound in the demanded acceleration
    critic_warmup: 8192       # value function only for the first 4 rollouts
    ent_coef: 0.0
    # exploration std 0.37: the packaged 0.14 (log-std -2) stays on the expert (52 % held-out)
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
    # with a constant 3e-4 every seed rose above the expert in its first 100-300k steps and then
    # fell back below it (training returns too, results/steer_arm_hard/README.md): a step size
    # that decays linearly to 0 lets the policy settle where it got to
    learning_rate: lin_2.0e-4
