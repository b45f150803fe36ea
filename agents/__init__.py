"""Who acts and how well: the Liapunov expert policy, SB3 training, residual RL, evaluation and
the ``findpath`` command.

``agents.LiapunovExpert`` is imported lazily, so that commands which do not learn (such as
``findpath reproduce``) do not pay for importing torch.
"""

from __future__ import annotations

__all__ = ["LiapunovExpert"]


def __getattr__(name: str):
    if name == "LiapunovExpert":
        from agents.expert import LiapunovExpert

        return LiapunovExpert
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
