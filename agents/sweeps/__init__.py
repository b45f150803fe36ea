"""The two sweeps, ``findpath benchmark`` (:mod:`agents.sweeps.benchmark`) and ``findpath tune``
(:mod:`agents.sweeps.tuning`), and what they share: Ray start-up, one thread per trial and
``Tuner.restore`` (:mod:`agents.sweeps.ray_session`), sweep-directory markers
(:mod:`agents.sweeps.sweep_dir`). Ray Tune, Optuna and rliable are the ``sweep`` extra: they are
imported where they are used, and a missing one is one line naming the extra.
"""
