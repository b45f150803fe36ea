# PPO from scratch, sized for wall time on a 2-core CPU with one torch thread
# (`python benchmarks/time_to_success.py`, results/time_to_success.md). Against ppo.yml: 32
# sub-envs of the native vector env with 64-step rollouts (the same 2048 decisions per update)
# and 10 epochs of 512-sample minibatches, so the same number of gradient steps per decision
# (10 x 4 per 2048 = 5 x 8 per 2048, 0.0195 per decision) in fewer, larger steps and a quarter of
# the policy calls per decision while collecting. Measured on the points, one seed each (800k
# decisions): 8 sub-envs x 256 steps / 5 epochs of 256 (ppo.yml) ~6.2k decisions/s; 32 x 64 /
# 5 epochs of 512 13.6k/s but half the gradient steps, and it left the hover plateau later
# (95 % at 700k); 64 x 64 / 2048-sample minibatches 21k/s, never left it by 800k; this file 95 %
# at 560k. The step size 1e-3, an initial exploration std of 0.6 (log-std -0.5) did not leave the
# plateau earlier. Everything else as ppo.yml. ppo.yml keeps the settings its committed rows and
# models were trained with (`findpath benchmark --report-only` compares a run's config.yml with
# the file; bc.yml and the residual blocks build on ppo.yml): use this file with
# `findpath train --algo ppo --conf-file configs/hyperparams/ppo_fast.yml`.
FindPath2Point-v0: &point
  n_timesteps: 800000
  policy: MlpPolicy
  n_envs: 32
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.01
  normalize: "dict(norm_obs=True, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
FindPath2Arm-v0:
  <<: *point
  n_timesteps: 1500000
  gamma: 0.995
