"""Shared test helpers."""

from __future__ import annotations

import base64
import json
import os
import pickle
import sys
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path

# Under pytest-xdist (the README's test command runs one worker per CPU) each worker compiles
# into a numba cache of its own: numba's cache index is not safe when two processes compile
# different variants of one kernel at once (findpath_env._numba, "One cache file per build")
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ["NUMBA_CACHE_DIR"] = os.path.join(
        tempfile.gettempdir(), f"findpath-numba-{os.getuid()}-{os.environ['PYTEST_XDIST_WORKER']}")
    if "numba" in sys.modules:
        sys.modules["numba"].core.config.reload_config()

import findpath_env  # noqa: E402
from agents.cli import main  # noqa: E402

#: the minimal system folder of docs/adding-a-system.md, registered as a user registers theirs:
#: from here on it is one of findpath_env.systems.SPECS, and every test parametrised over the
#: registered systems (tests/test_systems_generic.py, tests/test_specs.py) checks it too
KINEMATIC = findpath_env.register_systems("kinematic_points")

#: a PPO run small enough for a test (seconds)
PPO_SMOKE = ("n_steps=32", "batch_size=32", "n_epochs=1")


def train_smoke_point_model(out: Path, *hyperparams: str) -> Path:
    """``findpath train`` of a 64-step PPO on FindPath2Point-v0 into ``out``; its final model."""
    assert main(["train", "--algo", "ppo", "--env", "FindPath2Point-v0", "-n", "64", "--n-envs",
                 "2", "--eval-freq", "64", "--eval-episodes", "1", "--out", str(out),
                 "--no-progress-bar", "--hyperparams", *PPO_SMOKE, *hyperparams]) == 0
    return out / "final_model.zip"


def train_smoke_arm_residual(out: Path, conf_file: str) -> Path:
    """``findpath train --residual`` of a 64-step PPO on the arm hard tier with the hyperparameter
    file ``conf_file`` (name in ``configs/hyperparams/``) into ``out``; the run folder."""
    from findpath_env.scenario import config_dir

    conf = config_dir() / "hyperparams" / conf_file
    assert main(["train", "--algo", "ppo", "--residual", "--env", "FindPath2Arm-v0",
                 "--scenario", "random-hard", "-n", "64", "--seed", "0", "--conf-file", str(conf),
                 "--hyperparams", "n_envs=2", "n_steps=32", "batch_size=32", "critic_warmup=0",
                 "--eval-freq", "64", "--eval-episodes", "1", "--no-progress-bar",
                 "--out", str(out)]) == 0
    return out


@contextmanager
def trained_and_deployed_envs(out: Path):
    """``(config, trained, deployed)`` of the run folder ``out``: its resolved config and
    one-env SB3 VecEnvs with the training and the deployed env options
    (:func:`agents.training.sb3_env.env_options`), closed on leaving."""
    import yaml

    from agents.run_config import RunConfig
    from agents.training.sb3_env import make_sb3_env

    config = RunConfig.from_dict(yaml.safe_load((out / "config.yml").read_text()))
    trained = make_sb3_env(config, 1, 0)
    deployed = make_sb3_env(config, 1, 0, training=False)
    try:
        yield config, trained, deployed
    finally:
        trained.close()
        deployed.close()


def one_line_error(capsys, argv, *fragments) -> str:
    """``findpath ARGV`` fails with exit 2 and one line on stderr holding every fragment."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"findpath {argv[0]}: error: "), err
    for fragment in fragments:
        assert fragment in err, err
    return err


class WritesMarker:
    """Un-pickling this writes a file: the stand-in for any code a downloaded file could run."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return exec, (f"open({self.path!r}, 'w').write('ran')",)


def rewrite_zip(src, dst, change) -> None:
    """Copy the zip ``src`` to ``dst`` with ``change(name, bytes) -> bytes`` applied (returning
    None drops the member)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for name in zin.namelist():
            data = change(name, zin.read(name))
            if data is not None:
                zout.writestr(name, data)


def poisoned_data(data: bytes, marker, extra_key: str | None = None) -> bytes:
    """A model's ``data`` JSON with every cloudpickle payload replaced by one that writes
    ``marker`` (and, with ``extra_key``, one more setting that only such a payload holds)."""
    payload = base64.b64encode(pickle.dumps(WritesMarker(marker))).decode()
    table = json.loads(data)
    for item in table.values():
        if isinstance(item, dict) and ":serialized:" in item:
            item[":serialized:"] = payload
    if extra_key:
        table[extra_key] = {":type:": "<class 'object'>", ":serialized:": payload}
    return json.dumps(table).encode()


def admissible_states(system, params, k: int, rng, margin: float = 1.0):
    """``k`` random states of an N-point array interface (plane or space: positions and
    velocities interleaved per component) with every barrier above ``margin``."""
    import numpy as np

    width = len(system.state_names)
    out = np.empty((0, width))
    while len(out) < k:
        s = rng.uniform(-40.0, 40.0, (20 * k, width))
        s[:, 1::2] = rng.normal(0.0, 2.0, (20 * k, width // 2))  # velocities
        ok = np.all(system.barriers(s, params) > margin, axis=-1)
        out = np.concatenate([out, s[ok]])
    return out[:k]


def finite_difference_gradient(system, states, params):
    """dL/ds of an array interface by the five-point central difference, ``(k, S)``: step
    ``1e-5 * max(1, |s_j|)`` per component."""
    import numpy as np

    out = np.empty(states.shape)
    for j in range(states.shape[1]):
        h = 1e-5 * np.maximum(1.0, np.abs(states[:, j]))
        shifted = []
        for k in (2, 1, -1, -2):
            s = states.copy()
            s[:, j] += k * h
            shifted.append(system.liapunov(s, params))
        out[:, j] = (-shifted[0] + 8 * shifted[1] - 8 * shifted[2] + shifted[3]) / (12 * h)
    return out
