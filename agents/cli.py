"""The ``findpath`` command.

Each subcommand lives in its own module (:mod:`agents.commands` or :mod:`agents`), which provides
``add_arguments(parser)`` and ``run(args) -> int``. Errors a user can cause (bad flag values,
missing files, invalid scenarios, incompatible models) are reported as one line on stderr with a
non-zero exit status, never as a traceback (set ``FINDPATH_DEBUG=1`` to see one).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys

from agents.user_input import UserError

#: subcommand -> (module, one-line help)
COMMANDS = {
    "reproduce": ("agents.reproduce", "run the paper's four examples and write results/paper/"),
    "train": ("agents.commands.train", "train an SB3 agent (optionally residual on the expert), or BC / DAgger / BC + PPO from it"),
    "eval": ("agents.evaluate", "evaluate the expert or a saved model"),
    "benchmark": ("agents.commands.benchmark", "train and evaluate every baseline; write results/benchmark.*"),
    "tune": ("agents.commands.tune", "search an algorithm's hyperparameters with Optuna (on Ray Tune)"),
    "expert-map": ("agents.expert_map", "map where the expert succeeds, collides or is trapped"),
    "demos": ("agents.demos", "write expert demonstrations as a Minari dataset"),
    "leaderboard": ("agents.leaderboard", "write the documentation's leaderboard and the README's table from results/"),
}


def _available() -> dict[str, tuple[str, str]]:
    """The subcommands whose module is installed."""
    return {name: entry for name, entry in COMMANDS.items() if importlib.util.find_spec(entry[0])}


def build_parser(command: str | None = None, all_arguments: bool = True) -> argparse.ArgumentParser:
    """The ``findpath`` parser. With ``command``, only that subcommand's module is imported to
    add its arguments (the others still appear in the help): each module imports what its
    command needs (matplotlib, SB3, torch), and a command should not pay for the others'.
    Without ``command`` every module is imported, unless ``all_arguments`` is False: then none
    is (the top-level help and ``--version`` need no subcommand's arguments)."""
    parser = argparse.ArgumentParser(
        prog="findpath",
        description="Liapunov findpath benchmark: reproduce the paper, train, evaluate and "
                    "benchmark agents against the Liapunov expert.")
    from findpath_env._version import __version__

    parser.add_argument("--version", action="version", version=f"findpath {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_) in _available().items():
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(_module=module)
        if command == name or (command is None and all_arguments):
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    # torch with its default two threads is erratic on small CPUs; one thread unless told otherwise
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None, all_arguments=False)
    args = parser.parse_args(argv)
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except KeyboardInterrupt:
        print("findpath: interrupted", file=sys.stderr)
        return 130
    except (UserError, ValueError, OSError) as exc:
        if os.environ.get("FINDPATH_DEBUG"):
            raise
        print(f"findpath {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
