"""agents/evaluate.py: behaviour that mutation testing (results/mutation_report.md) found unpinned."""

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from agents.evaluate import _npoint_control, is_model_path, load_policy
from agents.user_input import UserError
from agents.vec_adapter import make_vector


def test_is_model_path_tells_model_files_from_the_expert_policies(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "expert").write_text("")  # a file of that name does not make it a model
    (tmp_path / "run").mkdir()
    assert not is_model_path("expert") and not is_model_path("expert-zoh")
    assert is_model_path("missing.zip") and is_model_path("missing.pth")  # by suffix
    assert is_model_path("run") and not is_model_path("missing")  # by existence


def test_expert_policies_env_options_and_actions():
    """``expert``: the env's expert-in-the-loop mode at residual scale 1 with a zero action;
    ``expert-zoh``: the plain env; a scenario is passed on."""
    options, make_act = load_policy("expert", "FindPath2Point-v0", "example1")
    assert options == {"scenario": "example1", "expert_in_the_loop": True, "residual_scale": 1.0}
    assert load_policy("expert", "FindPath2Point-v0", None)[0] == {
        "expert_in_the_loop": True, "residual_scale": 1.0}
    venv = make_vector("FindPath2Point-v0", 3, **options)
    obs, _ = venv.reset(seed=0)
    action = make_act(venv)(obs)
    assert action.shape == (3, 4) and action.dtype == np.float32 and not action.any()
    venv.close()
    options, make_act = load_policy("expert-zoh", "FindPath2Point-v0", "example1")
    assert options == {"scenario": "example1"}
    assert load_policy("expert-zoh", "FindPath2Point-v0", None)[0] == {}
    with pytest.raises(UserError, match="--policy must be one of"):
        load_policy("no-such-policy", "FindPath2Point-v0", None)


def _npoint_template(expert_in_the_loop: bool, expert_control=None):
    """The parts of FindPathNPoint-v0's template env that ``_npoint_control`` reads."""
    return SimpleNamespace(expert_in_the_loop=expert_in_the_loop, control_bound=10.0,
                           system=SimpleNamespace(expert_control=expert_control),
                           config=SimpleNamespace(residual_scale=0.5))


def test_npoint_control_is_the_clipped_action_in_plain_mode():
    action = np.array([[1.5, -3.0, 0.25, -0.5]], dtype=np.float32)
    control = _npoint_control(_npoint_template(False), None, None, action)
    np.testing.assert_array_equal(control, [[1.0, -1.0, 0.25, -0.5]])


def test_npoint_control_with_the_expert_clips_the_residual_and_maps_non_finite_values():
    """``clip(expert / B + scale * clip(a, -1, 1), -1, 1)`` with bound B = 10 and scale 0.5; a
    non-finite expert control (on a barrier's boundary) gives +-1 or 0, silently."""
    def expert_control(state, params):  # (inf, -inf, nan, 3, -3, 2): division by zero inside
        return np.array([[1.0, -1.0, 0.0, 3.0, -3.0, 2.0]]) / np.array([0, 0, 0, 1, 1, 1.0])

    action = np.array([[0.0, 0.0, 0.0, 3.0, -3.0, 0.2]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from the non-finite values
        control = _npoint_control(_npoint_template(True, expert_control), np.zeros((1, 12)),
                                  None, action)
    # 0.3 + 0.5 * 1 (the action 3 clipped to 1), -0.3 - 0.5, 0.2 + 0.5 * 0.2
    np.testing.assert_allclose(control, [[1.0, -1.0, 0.0, 0.8, -0.8, 0.3]], rtol=0, atol=1e-12)
