"""Training an SB3 agent on a findpath env, rl-baselines3-zoo style: what ``findpath train`` runs
(its arguments and the dispatch to :mod:`agents.imitation` are :mod:`agents.commands.train`).

    findpath train --algo sac --env FindPath2Arm-v0 -n 20000 --seed 0 --out runs/sac_arm
    findpath train --algo td3 --env FindPath2Arm-v0 --residual --out runs/rtd3_arm
    findpath train --resume --out runs/sac_arm            # continue a killed run
    findpath train --algo dagger --env FindPath2Point-v0 --demos DIR --out runs/dagger

``--algo bc``, ``dagger`` and ``bc-ppo`` learn from the expert's demonstrations
(:mod:`agents.imitation`, hyperparameters in ``configs/hyperparams/bc.yml``).

One module per job:

* :mod:`~agents.training.hyperparams`: hyperparameter files (zoo layout, the ``residual:`` block,
  ``--hyperparams`` overrides) and their ranges;
* :mod:`~agents.training.sb3_kwargs`: a block as the SB3 constructor's arguments;
* :mod:`~agents.training.configure`: a run's :class:`~agents.run_config.RunConfig` from the
  command line, and its ``config.yml``;
* :mod:`~agents.training.sb3_env`: the run's SB3 ``VecEnv`` over the native vector env;
* :mod:`~agents.training.callbacks`, :mod:`~agents.training.selection`: the EvalCallback and its
  order (success rate, then mean reward), checkpoints, the critic warm-up;
* :mod:`~agents.training.checkpoints`: model metadata, checkpoints, wall time;
* :mod:`~agents.training.warm_start`: bc-ppo's start from a BC model;
* :mod:`~agents.training.loop`: ``train()`` itself.

Output directory::

    config.yml              the resolved configuration (what --resume reads)
    checkpoint.json         pointer to the last complete checkpoint (written last, atomically)
    checkpoints/            model, replay buffer (off-policy) and VecNormalize statistics of
                            that checkpoint (the last two as plain .npz arrays, no pickles)
    best_model.zip          the EvalCallback's best evaluation: highest success rate, ties
                            broken by mean reward (not SB3's best mean reward: a shaped return
                            can prefer a checkpoint that succeeds less)
    final_model.zip         at the end of training
    evaluations.npz         EvalCallback log: timesteps, results, ep_lengths, successes
    tb/                     TensorBoard logs

Models are self-describing zips (:mod:`agents.model_io`): ``findpath eval --policy x.zip``.
Training runs on the env's native vector env through :class:`agents.vec_adapter.GymnasiumVecEnv`,
with one torch and one numba thread per process (:func:`agents.training.loop.one_thread`).

Resume: a checkpoint is complete once ``checkpoint.json`` points at it (files are written first,
each atomically). ``--resume`` reloads model, optimiser state (weights and JSON only, nothing
un-pickled: :mod:`agents.safe_load`), VecNormalize statistics and the
off-policy replay buffer, continues ``num_timesteps``, the TensorBoard run and the EvalCallback
log. SB3 calls callbacks before it stores a step's transition, so the replay buffer of a resumed
run lacks the one transition per sub-env of the step the checkpoint was taken at.
"""
