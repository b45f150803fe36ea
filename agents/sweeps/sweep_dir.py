"""Sweep directories of ``findpath benchmark`` and ``findpath tune``: a directory is claimed by a
marker (:data:`MARKER`) naming its command and settings (:func:`claim_sweep_dir`); the same
command resumes it; a directory of another command, with other settings, without a marker, or
corrupt, is refused untouched.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.user_input import UserError
from findpath_env.records import atomic_write


#: the marker file of a sweep directory: command, format and settings
MARKER = "findpath_sweep.json"
MARKER_FORMAT = 1


def _normalised(spec: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(spec))


def claim_sweep_dir(path: Path, command: str, spec: dict[str, Any], flag: str) -> bool:
    """Claim ``path`` for a sweep of ``command`` with settings ``spec`` (JSON-able); ``True``
    if it already holds that very sweep (resume). A :class:`UserError` naming ``flag``, with
    nothing written, if it holds anything else: another command's sweep, other settings,
    files without a marker, or an unreadable marker."""
    marker = path / MARKER
    if marker.exists():
        try:
            data = json.loads(marker.read_text())
            if not isinstance(data, dict) or data.get("format") != MARKER_FORMAT:
                raise ValueError("not a findpath sweep marker")
            theirs, spec_theirs = data["command"], data["spec"]
        except (ValueError, KeyError, UnicodeDecodeError) as exc:
            raise UserError(f"{flag} {str(path)!r}: {MARKER} is unreadable ({exc}); corrupt "
                            "sweep directory, left untouched: remove it or choose another") from None
        if theirs != command:
            raise UserError(f"{flag} {str(path)!r} holds a 'findpath {theirs}' sweep, not a "
                            f"'findpath {command}' one; choose another {flag}")
        ours = _normalised(spec)
        changed = sorted(k for k in set(ours) | set(spec_theirs) if ours.get(k) != spec_theirs.get(k))
        if changed:
            was = {k: spec_theirs.get(k) for k in changed}
            raise UserError(f"{flag} {str(path)!r} holds a sweep with other settings "
                            f"({', '.join(changed)} were {was}); rerun it with those or choose "
                            f"another {flag}")
        return True
    if path.exists() and any(path.iterdir()):
        raise UserError(f"{flag} {str(path)!r} is not empty and has no {MARKER}: not a findpath "
                        f"sweep directory, left untouched; choose another {flag}")
    path.mkdir(parents=True, exist_ok=True)
    atomic_write(marker, json.dumps({"format": MARKER_FORMAT, "command": command,
                                     "spec": _normalised(spec)}, indent=1))
    return False
