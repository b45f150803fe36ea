"""``findpath tune`` by job (the command's arguments are :mod:`agents.commands.tune`): the search
space (:mod:`.space`), one trial (:mod:`.trial`), the search on Ray Tune (:mod:`.ray_search`) or
in Optuna's own study (:mod:`.optuna_search`), and the outputs (:mod:`.results`).
"""
