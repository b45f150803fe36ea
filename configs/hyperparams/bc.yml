# Behaviour cloning, DAgger and BC + PPO (findpath train --algo bc | dagger | bc-ppo;
# agents/imitation.py), rl-baselines3-zoo layout: one block per env id.
# The learner is PPO's policy: architecture, log_std_init and observation normalisation come from
# configs/hyperparams/ppo.yml's block for the env, overridden by the `ppo:` block below (and by
# `--hyperparams ppo.<key>=v`), so a BC model is a PPO zip and bc-ppo continues it with PPO.
FindPath2Point-v0: &point
  demo_episodes: 50        # expert episodes collected into OUT/demos when --demos is not given
  loss: nll                # nll: -log pi(a_expert | s) of PPO's Gaussian; mse: on its mean action
  n_epochs: 10             # passes over the data (DAgger: per round, over all the data so far)
  batch_size: 256
  learning_rate: 1.0e-3    # Adam
  weight_decay: 0.0
  n_envs: 8                # sub-envs of DAgger's rollouts (native vector env)
  dagger_rounds: 16        # points, one seed: 86.6 % after 8 rounds, 99.2 % after 16
  dagger_episodes: 10      # episodes per DAgger round, labelled by the expert
  dagger_beta: 0.5         # round r acts with the expert w.p. beta * beta_decay^r at each step:
  dagger_beta_decay: 0.0   # 0.5 in round 0, the learner alone afterwards
  dagger_select: best      # keep the policy that did best on its learner-only rounds (or: last)
  warm_start_log_std: null # bc-ppo: PPO's exploration log-std after BC (null: BC's fitted one)
  ppo:                     # bc-ppo: overrides of ppo.yml's block
    n_timesteps: 750000    # half of PPO-from-scratch's 1.5M (the target: its final success in half the steps)
    critic_warmup: 16384   # value function only for the first 8 rollouts: the actor stays BC's
FindPath2Arm-v0:
  <<: *point
  dagger_rounds: 8         # arms, one seed: 99.0 % after 8 (the held expert: 98 %)
FindPathNPoint-v0:
  <<: *point               # N = 4 (ppo.yml's env_kwargs): the points' settings
