"""What every ``findpath`` subcommand uses to reject bad input: :class:`UserError` and the checks
that raise it.

The subcommand modules import these from here, not from :mod:`agents.cli`, so that the CLI
imports its subcommands and never the other way round. :func:`agents.cli.main` prints a
:class:`UserError` as one line on stderr with exit status 2.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any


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


def parse_key_values(items: list[str] | None, flag: str) -> dict[str, Any]:
    """``["k=v", ...]`` as a dict, each value parsed as YAML (``1e-3``, ``true``, ``[64, 64]``,
    ``3``); a :class:`UserError` naming ``flag`` for an item without ``=`` or a value YAML cannot
    parse."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UserError(f"{flag} expects key=value, got {item!r}")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise UserError(f"{flag} {key}: cannot parse value {value!r}") from None
    return out
