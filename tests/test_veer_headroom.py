"""benchmarks/veer_headroom.py: the rule's actions are what its docstring says, a zero rule is
the expert's closed loop exactly, and a smoke run writes its report with provenance."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from agents.envs import make_vector
from agents.evaluate import evaluate

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "veer_headroom.py"
spec = importlib.util.spec_from_file_location("veer_headroom", SCRIPT)
vh = importlib.util.module_from_spec(spec)
spec.loader.exec_module(vh)


def test_veer_turns_left_of_the_way_far_from_the_target_and_is_off_near_it():
    venv = make_vector("FindPathNPoint-v0", 3, num_objects=3, expert_in_the_loop=True)
    try:
        venv.reset(seed=5)
        u = venv.unwrapped
        state, params = u.state.reshape(3, 3, 4), u.params
        action = vh.veer(venv, 3, c=0.7, far=34.0)(None).reshape(3, 3, 2)
        targets = params[:, vh.param_blocks(3).targets].reshape(3, 3, 2)
        way = targets - state[:, :, [0, 2]]
        distance = np.linalg.norm(way, axis=-1)
        assert np.any(distance > 34) and np.any(distance <= 34)
        on = distance > 34
        # perpendicular to the way, of size c, and to its left (positive cross product)
        np.testing.assert_allclose(np.sum(action * way, axis=-1)[on], 0.0, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(action, axis=-1)[on], 0.7)
        assert np.all(np.cross(way, action)[on] > 0)
        assert np.all(action[~on] == 0)
    finally:
        venv.close()


def test_zero_veer_is_the_expert_closed_loop():
    rule = vh.cell(4, 0.3, 0.0, 0.0, episodes=6)  # the same episodes as findpath eval
    expert, _ = evaluate("expert", "FindPathNPoint-v0", None, 6, vh.HELDOUT_SEED,
                         env_kwargs={"num_objects": 4})
    for rate in vh.RATES:
        assert rule[rate] == pytest.approx(expert[rate])


def test_smoke_run_writes_the_report(tmp_path):
    assert vh.main(["--episodes", "4", "--objects", "2,3", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "veer_headroom.json").read_text())
    assert record["provenance"]["command"].startswith("python benchmarks/veer_headroom.py")
    assert len(record["rows"]) == 2 * len(vh.RULES)
    md = (tmp_path / "veer_headroom.md").read_text()
    assert "| N = 2 | N = 3 |" in md and "Command: `python benchmarks/veer_headroom.py" in md
    assert all(vh._name(*rule) in md for rule in vh.RULES)
