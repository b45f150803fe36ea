"""The ``findpath`` command.

Each subcommand lives in its own module of :mod:`agents`, which provides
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
from pathlib import Path

#: subcommand -> (module, one-line help)
COMMANDS = {
    "reproduce": ("agents.reproduce", "run the paper's four examples and write results/paper/"),
    "train": ("agents.train", "train an SB3 agent (optionally residual on the expert), or BC / DAgger / BC + PPO from it"),
    "eval": ("agents.evaluate", "evaluate the expert or a saved model"),
    "benchmark": ("agents.benchmark", "train and evaluate every baseline; write results/benchmark.*"),
    "tune": ("agents.tune", "search an algorithm's hyperparameters with Optuna (on Ray Tune)"),
    "expert-map": ("agents.expert_map", "map where the expert succeeds, collides or is trapped"),
    "demos": ("agents.demos", "write expert demonstrations as a Minari dataset"),
}


class UserError(Exception):
    """An error caused by the user's input: printed as one line, exit status 2."""


def output_dir(path: str | os.PathLike, flag: str = "--out", create: bool = True) -> Path:
    """``path`` as a directory (created if missing, unless ``create`` is false); a
    :class:`UserError` naming ``flag`` if it or one of its parents is a file. Call it before any
    work, so a bad flag costs nothing."""
    out = Path(path)
    if any(p.exists() and not p.is_dir() for p in (out, *out.parents)):
        raise UserError(f"{flag} {str(out)!r} must be a directory (created if missing), but it "
                        f"or one of its parents is a file")
    if create:
        out.mkdir(parents=True, exist_ok=True)
    return out


def at_least(value: int | float, minimum: int | float, flag: str) -> None:
    """A :class:`UserError` naming ``flag`` unless ``value`` is finite and ``>= minimum``."""
    if value != value or abs(value) == float("inf"):
        raise UserError(f"{flag} must be a finite number, got {value!r}")
    if not value >= minimum:
        raise UserError(f"{flag} must be >= {minimum}, got {value!r}")


def _available() -> dict[str, tuple[str, str]]:
    """The subcommands whose module is installed."""
    return {name: entry for name, entry in COMMANDS.items() if importlib.util.find_spec(entry[0])}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``findpath`` parser. With ``command``, only that subcommand's module is imported to
    add its arguments (the others still appear in the help): each module imports what its
    command needs (matplotlib, SB3, torch), and a command should not pay for the others'."""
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
        if command is None or command == name:
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    # torch with its default two threads is erratic on small CPUs; one thread unless told otherwise
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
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
    # ``python -m agents.cli`` runs this file as ``__main__``, while the subcommand modules raise
    # ``agents.cli.UserError`` (a second import of this file, a different class): call the
    # imported module's ``main`` so that ``except UserError`` catches it (else: a traceback)
    from agents.cli import main as _main

    sys.exit(_main())
