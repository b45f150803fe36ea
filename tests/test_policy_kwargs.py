"""Zoo's ``policy_kwargs`` / ``normalize`` strings are parsed, never evaluated."""

from pathlib import Path

import pytest
import rl_zoo3
import torch as th
import yaml

from agents.training.sb3_kwargs import parse_policy_kwargs
from agents.user_input import UserError


@pytest.mark.parametrize("text, expected", [
    ("dict(net_arch=[64, 64], log_std_init=-1.0)", {"net_arch": [64, 64], "log_std_init": -1.0}),
    ("dict(norm_obs=True, norm_reward=False)", {"norm_obs": True, "norm_reward": False}),
    ("dict(log_std_init=-2,\n   ortho_init=False,\n   activation_fn=nn.GELU,\n"
     "   net_arch=dict(pi=[256], vf=[256]),\n   )",
     {"log_std_init": -2, "ortho_init": False, "activation_fn": th.nn.GELU,
      "net_arch": {"pi": [256], "vf": [256]}}),
    ("dict(activation_fn=th.nn.Tanh, optimizer_class=th.optim.AdamW, "
     "optimizer_kwargs=dict(eps=1e-5), n_critics=2)",
     {"activation_fn": th.nn.Tanh, "optimizer_class": th.optim.AdamW,
      "optimizer_kwargs": {"eps": 1e-5}, "n_critics": 2}),
    ("{'net_arch': (32,), 'x': None, 'y': +3}", {"net_arch": (32,), "x": None, "y": 3}),
])
def test_zoo_strings_parse(text, expected):
    assert parse_policy_kwargs(text) == expected


def test_every_policy_kwargs_string_of_rl_zoo3_parses():
    """All of zoo's own hyperparameter files, except an SB3 optimiser outside the whitelist."""
    seen = 0
    for path in sorted((Path(rl_zoo3.__file__).parent / "hyperparams").glob("*.yml")):
        for block in (yaml.safe_load(path.read_text()) or {}).values():
            text = block.get("policy_kwargs") if isinstance(block, dict) else None
            if isinstance(text, str) and "RMSpropTFLike" not in text:
                assert isinstance(parse_policy_kwargs(text), dict), (path.name, text)
                seen += 1
    assert seen > 50


@pytest.mark.parametrize("text, fragment", [
    ("__import__('os').system('touch /tmp/findpath-pwned')", "is not a literal, dict(...)"),
    ("dict(x=().__class__.__bases__)", "unknown name '().__class__.__bases__'"),
    ("dict(activation_fn=nn.Module)", "unknown name 'nn.Module'"),
    ("dict(activation_fn=os.system)", "unknown name 'os.system'"),
    ("dict(**{'a': 1})", "is not a literal"),
    ("dict(net_arch=[64, 64]", "cannot be parsed"),
    ("[64, 64]", "policy_kwargs must be a dict"),
    ("dict(n=1 + 1)", "'1 + 1' is not a literal"),
])
def test_anything_else_is_refused_by_name(text, fragment):
    with pytest.raises(UserError, match="policy_kwargs") as err:
        parse_policy_kwargs(text)
    assert fragment in str(err.value)
    assert not Path("/tmp/findpath-pwned").exists()


def test_normalize_errors_name_normalize():
    from agents.training.sb3_env import make_sb3_env  # noqa: F401  (normalize goes through the same parser)

    with pytest.raises(UserError, match="^normalize 'dict\\(a=b\\)' cannot be parsed"):
        parse_policy_kwargs("dict(a=b)", "normalize")
