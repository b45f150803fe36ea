"""The subcommands that are only argument parsing, checks and dispatch: ``train``, ``benchmark``
and ``tune`` (each module has ``add_arguments(parser)`` and ``run(args)``; :mod:`agents.cli`
imports the chosen one by name). The work is in :mod:`agents.training` and :mod:`agents.sweeps`.
"""
