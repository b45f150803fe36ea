"""``findpath benchmark`` by job (the command's arguments and its order of steps are
:mod:`agents.commands.benchmark`): what a run is and where it lives (:mod:`.runs`), the held-out
evaluation (:mod:`.heldout`), a finished run against the settings asked for (:mod:`.settings`),
one trial (:mod:`.trial`), the trials on Ray Tune (:mod:`.ray_sweep`) or in this process
(:mod:`.local`), the rows (:mod:`.report`), learning curves (:mod:`.curves`) and
``benchmark.md`` (:mod:`.tables`).
"""
