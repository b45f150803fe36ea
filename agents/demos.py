"""``findpath demos``: expert demonstrations as a Minari dataset (the Farama format for offline RL).

    findpath demos --env FindPath2Point-v0 --episodes 50 --out datasets/point-expert-v0
    python -c "import minari; d = minari.MinariDataset('datasets/point-expert-v0/data')"
    MINARI_DATASETS_PATH=datasets python -c "import minari; minari.load_dataset('point-expert-v0')"

The demonstrator is :class:`agents.expert.LiapunovExpert` acting through the plain env (its
control held over each step, what any policy of the plain env can do: ``findpath eval --policy
expert-zoh``). Episode ``k`` is reset with seed ``seed + k`` (recorded in each episode's Minari
metadata), so the same ``--seed`` and ``--episodes`` write the same data, bit for bit.

Layout: ``DIR`` is a Minari dataset directory (``DIR/data/metadata.json`` and one Arrow file per
episode, ``data_format="arrow"``: Minari's HDF5 backend needs ``h5py``, which this stack does not
install). Its dataset id is ``DIR``'s name if that is a valid Minari id (``name-vN``), so that
``minari.load_dataset`` finds it under ``MINARI_DATASETS_PATH=DIR/..``; otherwise
``<env>-expert-v0`` (load it by path). Per episode of ``T`` steps (Minari's convention):

=====================  ================  ==========================================================
``observations``       ``(T+1, n_obs)``  float32, the reset observation first, the last one final
``actions``            ``(T, 4)``        float32 in ``[-1, 1]``: the expert's normalised controls
``rewards``            ``(T,)``          the env's reward
``terminations``       ``(T,)``          success or violation
``truncations``        ``(T,)``          the final time
``infos``              ``(T+1,)`` each   the env's numeric infos, the reset's first, with nested
                                         dicts flattened to ``outer/inner`` keys (``is_success``,
                                         ``time``, ``liapunov``, ``liapunov_rate``,
                                         ``arrival_time/<object>``, ``clearance/<type>``)
=====================  ================  ==========================================================

Non-numeric infos (``violation``, a name) are left out: Minari stores an info key as a fixed-shape
array over the episode; the violated type is the ``clearance/<type>`` that is negative at the end.
The env id and its keyword arguments (scenario, env options) are the dataset's ``env_spec``
(``dataset.recover_environment()`` rebuilds the env).

The dataset is built in a temporary directory beside ``DIR`` and renamed into place, so an
interrupted or failed run leaves nothing behind.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from agents.user_input import UserError, at_least, output_dir, parse_key_values

#: the Minari storage backend (HDF5 needs h5py, not part of this stack)
DATA_FORMAT = "arrow"
#: the dataset's metadata file, relative to ``DIR``
METADATA = Path("data") / "metadata.json"
ALGORITHM_NAME = "LiapunovExpert (agents.expert), zero-order hold"
#: Minari warns about metadata fields left empty; these are meaningless for a local dataset
_UNSET_FIELDS = ("code_permalink", "author_email")


# ---------------------------------------------------------------------- infos
def flat_info(info: dict[str, Any], prefix: str = "") -> dict[str, bool | int | float]:
    """The numeric entries of an env ``info``, nested dicts flattened to ``outer/inner`` keys;
    strings and other non-numbers dropped (Minari needs fixed-shape arrays per key)."""
    out: dict[str, bool | int | float] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out.update(flat_info(value, f"{prefix}{key}/"))
        elif isinstance(value, (bool, int, float, np.bool_, np.number)):
            out[f"{prefix}{key}"] = value.item() if isinstance(value, np.generic) else value
    return out


# ---------------------------------------------------------------------- collection
def collect_expert_episodes(env_id: str, episodes: int, seed: int,
                            env_kwargs: dict[str, Any] | None = None, progress: bool = True):
    """``(env, buffers)``: ``episodes`` expert episodes of ``gymnasium.make(env_id, **env_kwargs)``
    as Minari ``EpisodeBuffer``s, episode ``k`` reset with seed ``seed + k``."""
    import gymnasium as gym
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from tqdm.auto import tqdm

    from agents.expert import LiapunovExpert
    from agents.vec_adapter import check_env_id

    at_least(episodes, 1, "--episodes")
    check_env_id(env_id)
    env = gym.make(env_id, **(env_kwargs or {}))
    expert = LiapunovExpert(env)
    buffers = []
    for k in tqdm(range(episodes), desc="expert episodes", unit="ep", disable=not progress):
        obs, info = env.reset(seed=seed + k)
        observations, actions, rewards, terminations, truncations = [obs], [], [], [], []
        infos = {key: [value] for key, value in flat_info(info).items()}
        done = False
        while not done:
            action = expert.predict(obs)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(float(reward))
            terminations.append(bool(terminated))
            truncations.append(bool(truncated))
            for key, value in flat_info(info).items():
                infos[key].append(value)
            done = terminated or truncated
        buffers.append(EpisodeBuffer(
            id=k, seed=seed + k, observations=np.stack(observations), actions=np.stack(actions),
            rewards=rewards, terminations=terminations, truncations=truncations, infos=infos))
    return env, buffers


# ---------------------------------------------------------------------- files
def is_dataset(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a Minari dataset directory (holds ``data/metadata.json``)."""
    return (Path(path) / METADATA).is_file()


def check_output(out: str | os.PathLike, flag: str = "--out") -> Path:
    """``out`` as a path the dataset may be written to (missing, or an empty directory); else a
    :class:`UserError` naming ``flag``. Creates nothing."""
    out = Path(out)
    output_dir(out.parent, flag, create=False)
    if out.exists():
        if is_dataset(out):
            raise UserError(f"{flag} {str(out)!r} already holds a Minari dataset; remove it or "
                            "choose another directory")
        if not out.is_dir() or any(out.iterdir()):
            raise UserError(f"{flag} {str(out)!r} exists and is not a Minari dataset; choose a "
                            "new or empty directory")
    return out


def dataset_id_for(out: Path, env_id: str) -> str:
    """``out``'s name if it is a namespace-free Minari id (``name-vN``), else ``<env>-expert-v0``."""
    from minari.dataset.minari_dataset import parse_dataset_id

    try:
        namespace, _, _ = parse_dataset_id(out.name)
        if namespace is None:
            return out.name
    except (ValueError, TypeError):
        pass
    return f"{env_id.split('-v')[0].lower()}-expert-v0"


@contextlib.contextmanager
def _datasets_root(root: Path) -> Iterator[None]:
    """Point Minari's ``MINARI_DATASETS_PATH`` at ``root`` (where it creates datasets)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def write_dataset(env, buffers, out: str | os.PathLike, description: str) -> Path:
    """Write ``buffers`` (Minari ``EpisodeBuffer``s of ``env``) as a Minari dataset at ``out``,
    atomically: built in a temporary directory beside it, then renamed."""
    import minari

    # absolute: Minari joins a relative MINARI_DATASETS_PATH onto its own relative paths
    out = check_output(out).resolve()
    dataset_id = dataset_id_for(out, env.spec.id)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_root = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        with _datasets_root(tmp_root), warnings.catch_warnings():
            for field in _UNSET_FIELDS:
                warnings.filterwarnings("ignore", message=f"`{field}` is set to None")
            minari.create_dataset_from_buffers(
                dataset_id, buffers, env=env, eval_env=env.spec, algorithm_name=ALGORITHM_NAME,
                author="findpath", description=description, data_format=DATA_FORMAT)
        if out.exists():
            out.rmdir()  # empty (check_output); os.rename cannot replace it on every platform
        os.rename(tmp_root / dataset_id, out)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return out


def load_dataset(path: str | os.PathLike):
    """The Minari dataset at ``path`` (the dataset directory, or its ``data/``); a
    :class:`UserError` saying how to make one if there is none."""
    import minari

    p = Path(path)
    if not is_dataset(p) and (p / "metadata.json").is_file():
        p = p.parent
    if not is_dataset(p):
        raise UserError(f"--demos {str(path)!r} is not a Minari dataset; write one with "
                        "'findpath demos --env ID --episodes N --out DIR'")
    try:
        return minari.MinariDataset(p / "data")
    except (ValueError, KeyError, OSError) as exc:
        raise UserError(f"--demos {str(path)!r} cannot be read: {exc}".splitlines()[0]) from None


def transitions(dataset) -> tuple[np.ndarray, np.ndarray]:
    """``(observations (M, n_obs), actions (M, 4))`` float32: every state an action was taken in
    (an episode's final observation dropped) and that action."""
    obs, act = [], []
    for episode in dataset.iterate_episodes():
        obs.append(np.asarray(episode.observations[:-1], dtype=np.float32))
        act.append(np.asarray(episode.actions, dtype=np.float32))
    return np.concatenate(obs), np.concatenate(act)


def make_demos(env_id: str, scenario: str | None, episodes: int, out: str | os.PathLike,
               seed: int = 0, progress: bool = True,
               env_kwargs: dict[str, Any] | None = None) -> Path:
    """Collect ``episodes`` expert episodes of ``gymnasium.make(env_id, scenario=scenario,
    **env_kwargs)`` and write them to ``out`` (see the module docstring)."""
    from agents.vec_adapter import check_env_id, check_scenario

    at_least(episodes, 1, "--episodes")
    check_env_id(env_id)
    check_scenario(env_id, scenario, env_kwargs)
    out = check_output(out)
    kwargs = {**(env_kwargs or {}), **({"scenario": scenario} if scenario else {})}
    env, buffers = collect_expert_episodes(env_id, episodes, seed, kwargs, progress)
    description = (f"{episodes} episodes of the Liapunov expert (agents.expert.LiapunovExpert, "
                   f"zero-order hold) on {env_id}, scenario {scenario or 'random'}; episode k "
                   f"reset with seed {seed} + k. Written by 'findpath demos'.")
    try:
        return write_dataset(env, buffers, out, description)
    finally:
        env.close()


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default="FindPath2Arm-v0", help="env id")
    parser.add_argument("--scenario", default=None, help="random (default), exampleN or a YAML path")
    parser.add_argument("--episodes", type=int, required=True, help="number of expert episodes")
    parser.add_argument("--out", required=True,
                        help="dataset directory to create (new or empty; e.g. datasets/point-expert-v0)")
    parser.add_argument("--seed", type=int, default=0, help="episode k is reset with seed + k")
    parser.add_argument("--env-kwargs", nargs="+", metavar="K=V", default=None,
                        help="env options, values read as YAML (FindPathNPoint-v0: num_objects=4 dim=3)")
    parser.add_argument("--no-progress-bar", action="store_true")


def run(args: argparse.Namespace) -> int:
    out = make_demos(args.env, args.scenario, args.episodes, args.out, args.seed,
                     progress=not args.no_progress_bar,
                     env_kwargs=parse_key_values(args.env_kwargs, "--env-kwargs"))
    dataset = load_dataset(out)
    print(f"wrote {dataset.total_episodes} expert episodes ({dataset.total_steps} steps) of "
          f"{args.env} -> {out}")
    return 0
