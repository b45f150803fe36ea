# Residual PPO that waits until the expert is stuck (the env's residual_gate="stalled"): the
# residual is gated out until a gripper, away from its target, has been slower than the trap
# speed for the trap duration, and acts from then to the end of the episode. Every episode the
# expert does not get stuck in stays the expert's exactly, so one model trained on the hard tier
# keeps the expert's success wherever the expert succeeds; what it can add is rescues. Why these
# settings, by measurement (results/residual_escape_stalled.md, 200 hard-tier episodes): after
# the stall a constant push at the full control bound (residual scale 1, in the control space)
# held for 8 s rescues up to a fifth of the expert's failures (best single push 61.0 % against
# the expert's 52.0 %, 0.5 % violations); at scale 0.3 almost none (2 %). The rest as
# ppo_steered.yml: exploration std 0.37, no entropy bonus, the step size decaying linearly.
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
    # half the hard tier's episodes never stall and the stalled ones wait about 10 s of their
    # 30 for the gate: a third of the decisions can act, so twice the steered residual's 400k
    n_timesteps: 1000000
    env_kwargs:
      residual_gate: stalled
    residual_scale: 1.0       # after the stall: up to the full control bound on top of the law
    critic_warmup: 8192       # value function only for the first 4 rollouts
    ent_coef: 0.0
    policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
    learning_rate: lin_2.0e-4
