"""Provenance of results (command, commit, machine, date) and atomic writes.

Everything written to ``results/`` says what produced it (:func:`provenance`, :func:`footer`) and
is written through a temporary file in the same directory and a rename (:func:`atomic_path`,
and its forms :func:`atomic_write_with`, :func:`atomic_write_bytes`, :func:`atomic_write`), so an
interrupted run never leaves a half-written file. Models and checkpoints (``agents``) are written
through the same :func:`atomic_path`.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import platform
import subprocess
import tempfile
from pathlib import Path
from typing import Callable, Iterator

_REPO = Path(__file__).resolve().parents[1]


def _git(*args: str) -> str | None:
    """Output of ``git args`` in the repository holding this package (``None`` without git)."""
    try:
        done = subprocess.run(["git", *args], capture_output=True, text=True, timeout=10, cwd=_REPO)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_commit() -> str:
    """Short commit hash, with ``+uncommitted`` when code or configs differ from it; for an
    installed package (no checkout of its own around it) the package's version instead."""
    top = _git("rev-parse", "--show-toplevel")
    sha = _git("rev-parse", "--short", "HEAD")
    if sha is None or top is None or Path(top).resolve() != _REPO:
        # a wheel in site-packages: its directory is no checkout (even when a venv inside
        # one holds it)
        from findpath_env._version import __version__

        return f"findpath {__version__} (installed package, no checkout)"
    if _git("status", "--porcelain", "--", "agents", "findpath_env", "configs", "benchmarks"):
        sha += "+uncommitted"
    return sha


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine() -> str:
    """CPU model, core count, OS and Python version of this machine."""
    return (f"{_cpu()}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}, "
            f"Python {platform.python_version()}")


def provenance(command: str) -> dict[str, str]:
    """What produced a result: ``command``, ``commit``, ``machine``, ``date`` and a one-line
    ``markdown`` summary of them."""
    import numpy

    info = {
        "command": command, "commit": git_commit(), "machine": machine(),
        "numpy": numpy.__version__,
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    }
    info["markdown"] = (f"Command: `{command}` · commit `{info['commit']}` · {info['machine']}, "
                        f"NumPy {info['numpy']} · {info['date']}")
    return info


def footer(prov: dict[str, str]) -> str:
    """One-line figure footer naming command, commit, machine and date."""
    return f"{prov['command']} | commit {prov['commit']} | {prov['machine']} | {prov['date']}"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s directory; when the block succeeds, rename it to
    ``path`` (``os.replace`` is atomic on one file system), else remove it. The one way this
    repository writes a file. The temporary name ends with ``suffix`` (default ``path``'s own),
    for writers that append one when it is missing (``np.savez``: ``.npz``, SB3's ``save``:
    ``.zip``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=".tmp" + (path.suffix if suffix is None else suffix))
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results and models are shared files
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def atomic_write_with(path: str | os.PathLike, write: Callable[[str], None]) -> None:
    """Call ``write(tmp_path)`` on a temporary file next to ``path``, then rename it to ``path``
    (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        write(str(tmp))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    atomic_write_with(path, lambda tmp: Path(tmp).write_bytes(data))


def atomic_write(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))
