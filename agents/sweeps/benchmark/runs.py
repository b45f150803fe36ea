"""What a benchmark run is and where it lives: the policies and envs, the tiers, a :class:`Run`
(policy, env, tier, seed) and its directory ``<runs-dir>/<policy>/<env>/<tier>/seed<k>/``, the
model it is scored by, and the protocol its ``config.yml`` records.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from agents.sbx_state import SBX_ALGOS


#: what ``findpath train --algo`` learns from the expert's demonstrations (agents/imitation.py)
IMITATION_POLICIES = ("bc", "dagger", "bc-ppo")
#: what ``--algos`` runs by default
DEFAULT_POLICIES = ("ppo", "sac", "td3", "residual-ppo", "residual-sac", "residual-td3") + \
    IMITATION_POLICIES
#: every policy ``--algos`` may name: the defaults and SBX's learners (JAX, the 'sbx' extra)
POLICIES = DEFAULT_POLICIES + SBX_ALGOS
ENVS = ("FindPath2Point-v0", "FindPath2Arm-v0")
#: the tier every env has: its packaged random scenario distribution
DEFAULT_TIER = "random"


@dataclass(frozen=True)
class Run:
    """One trial of the sweep: a policy trained on an env's tier with one seed."""
    policy: str
    env: str
    tier: str
    seed: int

    @property
    def algo(self) -> str:
        return self.policy.removeprefix("residual-")

    @property
    def residual(self) -> bool:
        return self.policy.startswith("residual-")

    @property
    def imitation(self) -> bool:
        return self.policy in IMITATION_POLICIES

    @property
    def steps_sized(self) -> bool:
        """Trained for a number of env steps under an EvalCallback (all but BC and DAgger, which
        are sized by epochs and rounds)."""
        return self.policy not in ("bc", "dagger")

    def dir(self, runs: Path) -> Path:
        return runs / self.policy / self.env / tier_slug(self.tier) / f"seed{self.seed}"


def model_file(run_dir: Path) -> Path:
    """The model a run is scored by: ``best_model.zip`` (chosen by its EvalCallback) if it has
    one, else ``final_model.zip`` (BC and DAgger, which have no EvalCallback)."""
    best = run_dir / "best_model.zip"
    return best if best.exists() else run_dir / "final_model.zip"


def tier_slug(tier: str) -> str:
    """``tier`` as one path component (a scenario YAML path keeps its file name's stem)."""
    name = Path(tier).stem if tier.endswith((".yaml", ".yml")) else tier
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name)


def resolve_tier(tier: str) -> str:
    """A tier that names a scenario file as an absolute path (trials run in other directories)."""
    return str(Path(tier).resolve()) if Path(tier).is_file() else tier


def suffix(env: str, tier: str) -> str:
    """``<env>`` for the default tier, ``<env>_<tier>`` otherwise (file names of models, plots)."""
    return env if tier == DEFAULT_TIER else f"{env}_{tier_slug(tier)}"


#: what a run's ``config.yml`` records of the protocol a row's seeds must share
PROTOCOL_KEYS = ("n_timesteps", "eval_freq", "eval_episodes")


def protocol(run_dir: Path) -> dict[str, Any]:
    """``n_timesteps``, ``eval_freq``, ``eval_episodes`` of a run (None each for BC and DAgger,
    which have neither a step budget nor an EvalCallback)."""
    config = read_yaml(run_dir / "config.yml")
    if "imitation" in config:  # BC's or DAgger's config (bc-ppo's is its PPO run's)
        return dict.fromkeys(PROTOCOL_KEYS)
    return {k: config.get(k) for k in PROTOCOL_KEYS}


def read_yaml(path: Path) -> dict:
    return yaml.safe_load(path.read_text()) if path.exists() else {}
