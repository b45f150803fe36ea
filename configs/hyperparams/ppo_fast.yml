# PPO from scratch, sized for wall time on a 2-core CPU with one torch thread
# (`python benchmarks/time_to_success.py`, results/time_to_success.md). Against ppo.yml: 32
# sub-envs of the native vector env with 64-step rollouts (the same 2048 decisions per update)
# and 10 epochs of 512-sample minibatches, so the same number of gradient steps per decision
# (10 x 4 per 2048 = 5 x 8 per 2048, 0.0195 per decision) in fewer, larger steps and a quarter of
# the policy calls per decision while collecting. Probes on one point seed (800k decisions):
# 32 x 64 with 5 epochs of 512 (half the gradient steps) left the hover plateau later (95 % at
# 700k); 64 x 64 with 2048-sample minibatches never left it by 800k, nor did a step size of 1e-3
# or an initial exploration std of 0.6. Trained on the default tiers alone, five seeds
# (results/time_to_success_probes/default_tier_only.md): the points 95 % at 340-760k decisions,
# the arms 84.8-93.0 % held-out, and seed 4 stayed on the plateau on both tiers.
# Everything else as ppo.yml. The point block trains on `random-plus-anywhere` (half the default
# tier's episodes, half starts anywhere in the arena nearly at rest: train_env_kwargs) and selects
# and scores on the run's tier: on the default tier alone PPO's exploration never produced a
# success for 340k-800k decisions (the hover plateau: it brakes and stands), one seed in five
# never left it; with the spread starts every seed reached 95 % by 120k-200k decisions, a median
# of 27 s (results/time_to_success.md, docs/research/time-to-a-good-policy.md). The arm block
# trains on `random-plus-near` (half the episodes start near the targets): on the default tier
# alone one seed in five never had a success in 1.5M decisions; with them every seed is at 92 % or
# more held-out. ppo.yml keeps the settings its committed rows and models were trained with
# (`findpath benchmark --report-only` compares a run's config.yml with the file; bc.yml and the
# residual blocks build on ppo.yml): use this file with `findpath train --algo ppo --conf-file
# configs/hyperparams/ppo_fast.yml`.
FindPath2Point-v0: &point
  n_timesteps: 400000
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
  # the training envs' start distribution (configs/scenarios/point_random-plus-anywhere.yaml);
  # the EvalCallback, the model file and `findpath benchmark` use the run's scenario
  train_env_kwargs: {scenario: random-plus-anywhere}
FindPath2Arm-v0:
  <<: *point
  # half the training episodes start near the targets (configs/scenarios/arm_random-plus-near.yaml)
  train_env_kwargs: {scenario: random-plus-near}
  # 2.5M: at 1.5M one seed of five had stalled at 68-88 % (EvalCallback) since 750k; trained on,
  # it reached 90 % at 2.05M and 96 % at 2.2M
  n_timesteps: 2500000
  gamma: 0.995
