# The arm generalist: residual PPO that steers the Liapunov law, trained on the hard tier from
# the start and deployed behind the stall gate (docs/research/better-than-the-expert.md):
#   findpath benchmark --local --conf-file configs/hyperparams/ppo_steered_gated.yml \
#     --algos residual-ppo --envs FindPath2Arm-v0 --tiers random-hard --score-tiers random,random-hard
# Training is ppo_steered.yml's, unchanged. The model is selected (EvalCallback) and used with
# residual_gate: stalled, so it acts only once an arm has stalled away from its target; until
# then every episode is the expert's, bit for bit. Trained gated from the start instead, the
# residual sees stalls only and did not learn a push out of them (45-58 % on the hard tier at
# 540k decisions, one seed); trained ungated, it learns the pushes that leave the law's
# equilibria, and the gate keeps it out of the episodes the expert completes.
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
    env_kwargs:
      residual_space: acceleration
    # the EvalCallback's env and the model file's env options: the gate in front of the residual
    deploy_env_kwargs:
      residual_gate: stalled
    residual_scale: 10
    critic_warmup: 8192
    ent_coef: 0.0
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
    learning_rate: lin_2.0e-4
