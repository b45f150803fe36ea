"""The package's version: the installed distribution's (``importlib.metadata``), else the
``pyproject.toml`` of the checkout this package sits in, else ``0+unknown``."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

DISTRIBUTION = "findpath"


def package_version() -> str:
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        pass
    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    try:
        import tomllib

        return str(tomllib.loads(pyproject.read_text())["project"]["version"])
    except (ImportError, OSError, KeyError, ValueError):
        return "0+unknown"


__version__ = package_version()
