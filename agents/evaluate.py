"""``findpath eval``: evaluate the expert or a trained model on the native vector env.

    findpath eval --policy expert --env FindPath2Arm-v0 --episodes 1000 --seed 2000000 --json
    findpath eval --policy results/models/residual-sac_FindPath2Arm-v0.zip --episodes 500
    findpath eval --policy expert --env FindPathNPoint-v0 --env-kwargs num_objects=3 --json

``--env-kwargs k=v ...`` are passed to the env (``gymnasium.make_vec``), each value read as YAML;
``FindPathNPoint-v0``'s ``num_objects`` (2..8, default 4) is the one they exist for. A model's
own env options (its ``findpath.json``, e.g. the ``num_objects`` it was trained with) come from
its file; ``--env-kwargs`` override them.

Policies:

* ``expert`` — the Liapunov law in closed loop: the env's expert-in-the-loop mode with a zero
  residual, the expert recomputed in every RK4 stage (the paper's integration);
* ``expert-zoh`` — :class:`agents.expert.LiapunovExpert` acting through the plain env, its control
  held over each step (what any policy of the plain env can do);
* ``PATH.zip`` — a model written by ``findpath train`` (:mod:`agents.model_io`): its algorithm,
  env options (residual mode) and observation normalisation come from the file; or any SB3 model
  zip (``--algo``, or detected from the file; ``--env`` needed);
* ``FOLDER`` — an rl-baselines3-zoo run (``logs/<algo>/<env>_<n>/``): algorithm, env, env kwargs
  and ``vecnormalize.pkl``'s observation statistics from its files;
* ``PATH`` — a policy saved with SB3's ``policy.save()`` (behaviour cloning), or a findpath policy
  zip (:func:`agents.model_io.save_policy`).

Nothing is un-pickled: models are rebuilt from their weights and JSON, and the zoo's and the
policy files' pickles are read with allow-listed classes only (:mod:`agents.safe_load`); a file
that needs more is refused unless ``--trust-pickle``. The metrics are the same for every policy.

All sub-envs run in one batched call; metrics are accumulated streaming by
:mod:`agents.metrics`. ``N = min(episodes, MAX_ENVS)`` sub-envs, sub-env ``i`` reset with seed
``seed + i`` and then from its own generator, each running its share of the episodes: the same
``--episodes`` and ``--seed`` give the same episodes, bit for bit.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from agents.user_input import UserError, at_least, parse_key_values
from agents.metrics import TRAP_THRESHOLDS, EpisodeAccumulator, EpisodeTable, summarize

MAX_ENVS = 1000
EXPERT_POLICIES = ("expert", "expert-zoh")


# ---------------------------------------------------------------------- policies
def is_model_path(policy: str) -> bool:
    """Whether ``--policy`` names a model file or folder rather than one of :data:`EXPERT_POLICIES`."""
    return policy not in EXPERT_POLICIES and (policy.endswith((".zip", ".pth")) or Path(policy).exists())


class _ZooLoader(yaml.SafeLoader):
    """YAML's safe loader plus the one Python tag rl-baselines3-zoo writes (``OrderedDict``,
    read as a dict): zoo's own ``enjoy`` reads these files with ``UnsafeLoader``."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict:
    pairs = loader.construct_sequence(node.value[0], deep=True) if node.value else []
    return {k: v for k, v in pairs}


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
                           _ordered_dict)


def _zoo_yaml(path: Path) -> dict[str, Any]:
    try:
        with open(path) as fh:
            out = yaml.load(fh, Loader=_ZooLoader)  # noqa: S506 (a safe loader subclass)
    except yaml.YAMLError as exc:
        raise UserError(f"{str(path)!r} cannot be read safely: {str(exc).splitlines()[0]}") from None
    return out if isinstance(out, dict) else {}


def _zoo_run(folder: Path) -> tuple[Path, dict[str, Any], Path]:
    """``(model zip, args, settings dir)`` of an rl-baselines3-zoo run folder
    (``logs/<algo>/<env>_<n>/``: ``<env>.zip``, else ``best_model.zip``, and ``<env>/args.yml``)."""
    found = sorted(folder.glob("*/args.yml"))
    if not found:
        raise UserError(f"--policy {str(folder)!r} is a folder but not an rl-baselines3-zoo run "
                        "(no <env>/args.yml)")
    settings = found[0].parent
    args = _zoo_yaml(found[0])
    for name in (f"{args.get('env', settings.name)}.zip", "best_model.zip"):
        if (folder / name).is_file():
            return folder / name, args, settings
    raise UserError(f"zoo run {str(folder)!r} has no model ({settings.name}.zip or best_model.zip)")


def describe_model(policy: str, algo: str | None = None, trust_pickle: bool = False
                   ) -> tuple[str, dict[str, Any]]:
    """``(file to load, meta)`` of a model given as ``--policy``: a findpath zip (its own
    ``findpath.json``), a plain SB3 zip (``algo`` or detected from the file; env unknown), an
    rl-baselines3-zoo run folder (algorithm, env, env kwargs and observation normalisation from
    its files) or a ``policy.save()`` file. ``meta`` has ``algo``, ``env`` (None if unknown),
    ``env_options`` and ``obs_normalization``."""
    import zipfile

    from agents.model_io import META_NAME, POLICY_ALGO, read_meta
    from agents.safe_load import detect_algo, read_data, read_vecnormalize_stats
    from agents.model_io import ALGO_NAMES

    path = Path(policy)
    if not path.exists():
        raise UserError(f"model file {policy!r} does not exist")
    if path.is_dir():
        model, args, settings = _zoo_run(path)
        config = _zoo_yaml(settings / "config.yml") if (settings / "config.yml").is_file() else {}
        options = {**(config.get("env_kwargs") or {}), **(args.get("env_kwargs") or {})}
        vecnorm = settings / "vecnormalize.pkl"
        stats = read_vecnormalize_stats(vecnorm, trust_pickle) if vecnorm.is_file() else None
        meta = {"algo": algo or args.get("algo"), "env": args.get("env"), "env_options": options,
                "obs_normalization": stats}
        if meta["algo"] not in ALGO_NAMES:
            raise UserError(f"zoo run {policy!r} was trained with {meta['algo']!r}; findpath "
                            f"evaluates {list(ALGO_NAMES)}")
        return str(model), meta
    if not zipfile.is_zipfile(path):  # SB3 zips, findpath zips and torch files are all zips
        raise UserError(f"model file {policy!r} cannot be read: not a zip file (expected an SB3 "
                        "or findpath model zip, or a policy.save() file)")
    with zipfile.ZipFile(path) as zf:
        members = zf.namelist()
    if META_NAME in members:
        return policy, read_meta(path)
    if "data" in members:
        found = algo or detect_algo(read_data(path))
        if found not in ALGO_NAMES:
            raise UserError(f"cannot tell the algorithm of SB3 model {policy!r}; pass --algo "
                            f"(one of {list(ALGO_NAMES)})")
        return policy, {"algo": found, "env": None, "env_options": {}, "obs_normalization": None}
    # anything else: a policy saved with SB3's policy.save() (a torch file)
    return policy, {"algo": POLICY_ALGO, "env": None, "env_options": {}, "obs_normalization": None}


def load_policy(policy: str, env_id: str, scenario: str | None, device: str = "cpu",
                algo: str | None = None, trust_pickle: bool = False
                ) -> tuple[dict[str, Any], Callable[[Any], Callable[[np.ndarray], np.ndarray]]]:
    """``(env options, make_act)``: the env options the policy needs and a factory that, given
    the vector env, returns ``act(obs (N, D)) -> actions (N, A)`` (``A`` the env's action size).
    Models load from weights and JSON only (:mod:`agents.safe_load`)."""
    from agents.envs import residual_env_kwargs

    base = {"scenario": scenario} if scenario else {}
    if policy == "expert":
        options = {**base, **residual_env_kwargs(1.0)}
        def make_zero(venv):
            shape = venv.single_action_space.shape
            return lambda obs: np.zeros((obs.shape[0],) + shape, dtype=np.float32)
        return options, make_zero
    if policy == "expert-zoh":
        def make(venv):
            from agents.expert import LiapunovExpert

            expert = LiapunovExpert(venv)
            return lambda obs: expert.predict(obs, deterministic=True)[0]
        return base, make
    if not is_model_path(policy):
        raise UserError(f"--policy must be one of {list(EXPERT_POLICIES)}, a model .zip, a "
                        f"policy file or an rl-baselines3-zoo run folder, got {policy!r}")
    from agents.model_io import POLICY_ALGO, check_spaces, normalize_obs

    file, meta = describe_model(policy, algo, trust_pickle)
    if meta["env"] is not None and meta["env"] != env_id:
        raise UserError(f"model {policy!r} was trained on {meta['env']}, not {env_id}")
    options = dict(meta.get("env_options") or {})
    if scenario:
        options["scenario"] = scenario
    stats = meta.get("obs_normalization")

    def make(venv):
        spaces = (venv.single_observation_space, venv.single_action_space)
        if meta.get("shared_policy"):  # one policy per object, at the env's N
            from agents.safe_load import load_sb3_zip
            from agents.model_io import algo_class
            from agents.shared_policy import row_space, shared_act
            from findpath_env.envs.vector import template_env

            t = template_env(venv)
            model = load_sb3_zip(file, algo_class(meta["algo"]), row_space(t.dim),
                                 spaces[1].__class__(-1.0, 1.0, (t.dim,), dtype=np.float32),
                                 device=device, trust_pickle=trust_pickle)
            return shared_act(model, t.num_objects, t.dim)
        if meta["algo"] == POLICY_ALGO:
            model = _load_policy_member(file, device, trust_pickle)
        else:
            from agents.safe_load import load_sb3_zip
            from agents.model_io import algo_class

            model = load_sb3_zip(file, algo_class(meta["algo"]), *spaces, device=device,
                                 trust_pickle=trust_pickle)
        check_spaces(model, *spaces, policy)
        return lambda obs: model.predict(normalize_obs(obs, stats), deterministic=True)[0]
    return options, make


def _load_policy_member(file: str, device: str, trust_pickle: bool):
    """A ``policy.save()`` policy: the file itself, or the ``policy.pth`` member of a findpath
    policy zip (:func:`agents.model_io.save_policy`)."""
    import io
    import zipfile

    from agents.model_io import POLICY_MEMBER
    from agents.safe_load import load_policy_file

    if zipfile.is_zipfile(file):
        with zipfile.ZipFile(file) as zf:
            if POLICY_MEMBER in zf.namelist():
                return load_policy_file(io.BytesIO(zf.read(POLICY_MEMBER)), device, trust_pickle,
                                        name=f"{file}:{POLICY_MEMBER}")
    return load_policy_file(file, device, trust_pickle)


# ---------------------------------------------------------------------- the loop
def _view(venv) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Parameters ``(R, P)``, the ``K`` object / gripper positions ``(R, dim K)`` (object ``k`` at
    ``dim k .. dim k + dim - 1``; dim 3 for point masses in space), the distances to the targets ``(R, K)`` and the control applied in the last
    step ``(R, A)`` in action units, of the vector env's ``R`` rows. The distances and the control
    are the task output's ``distance`` and ``control`` columns (every env's ``output_columns``)."""
    from findpath_env.envs.vector import template_env

    u = venv.unwrapped
    params, state = u.params, u.state
    c = template_env(venv).output_columns
    out = u.task_output
    return params, u.system.positions(state, params), out[:, c.distance], out[:, c.control]


def run_episodes(venv, act: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int | None,
                 initial_states: np.ndarray | None = None,
                 advance: Callable[[int], None] | None = None) -> EpisodeTable:
    """Run ``episodes`` episodes on the native vector env (NextStep autoreset; ``seed + i``
    seeds sub-env ``i``) and return their table, in the order the episodes finished.
    ``initial_states`` ``(N, n_state)`` starts the first episode of each row there (then
    ``episodes`` must be ``N``: one episode per row). ``advance(n)`` is told how many episodes
    finished in each step (a progress bar: :func:`agents.progress.episode_progress`)."""
    from findpath_env.envs.vector import template_env

    template = template_env(venv)
    objects = len(template.object_names)
    n = venv.num_envs
    idx = [template.system.param_names.index(f"rp{k + 1}") for k in range(objects)]
    quota = episodes // n + (np.arange(n) < episodes % n)
    if initial_states is not None and episodes != n:
        raise ValueError(f"initial_states needs one episode per row ({n}), got {episodes}")
    options = None if initial_states is None else {"state": initial_states}
    obs, info = venv.reset(seed=seed, options=options)
    names = tuple(k for k in info["clearance"] if not k.startswith("_"))
    params, pos, dist, _ = _view(venv)
    acc = EpisodeAccumulator(n, names, TRAP_THRESHOLDS[template.system_name], objects,
                             dim=pos.shape[1] // objects)
    acc.begin(np.ones(n, dtype=bool), pos, dist)
    finished = np.zeros(n, dtype=np.int64)
    prev_time = np.zeros(n)
    resetting = np.zeros(n, dtype=bool)  # rows the env resets (instead of stepping) this step
    while np.any(finished < quota):
        action = np.asarray(act(obs), dtype=np.float32).reshape(venv.action_space.shape)
        obs, reward, term, trunc, info = venv.step(action)
        params, pos, dist, control = _view(venv)
        if resetting.any():
            acc.begin(resetting, pos, dist)
        done = np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool)
        time = np.asarray(info["time"], dtype=np.float64)
        active = (finished < quota) & ~resetting
        acc.update(
            active=active, dt=time - np.where(resetting, 0.0, prev_time),
            positions=pos, target_distance=dist,
            target_radius=params[:, idx], control=control,
            liapunov_rate=np.asarray(info["liapunov_rate"], dtype=np.float64),
            clearance=np.stack([np.asarray(info["clearance"][k], dtype=np.float64) for k in names],
                               axis=1),
            reward=np.asarray(reward, dtype=np.float64), done=done,
            is_success=np.asarray(info["is_success"], dtype=bool),
            violation=np.asarray(info["violation"]), time=time)
        finished += active & done
        if advance is not None:
            advance(int(np.count_nonzero(active & done)))
        prev_time, resetting = time, done
    return acc.table()


def evaluate(policy: str, env_id: str, scenario: str | None, episodes: int, seed: int,
             n_envs: int | None = None, device: str = "cpu", algo: str | None = None,
             trust_pickle: bool = False, progress: bool = False,
             env_kwargs: dict[str, Any] | None = None) -> tuple[dict, EpisodeTable]:
    """``(summary, table)`` of ``episodes`` episodes of ``policy`` on ``env_id``; ``env_kwargs``
    (e.g. ``{"num_objects": 3}``) override the env options the policy brings."""
    from agents.envs import make_vector, one_numba_thread
    from agents.progress import episode_progress

    at_least(episodes, 1, "--episodes")
    if n_envs is not None:
        at_least(n_envs, 1, "--n-envs")
    options, make_act = load_policy(policy, env_id, scenario, device, algo, trust_pickle)
    options.update(env_kwargs or {})
    one_numba_thread()
    try:
        venv = make_vector(env_id, int(n_envs or min(episodes, MAX_ENVS)), **options)
    except TypeError as exc:  # an env option the env does not take (the env lists its keywords)
        raise UserError(f"env options {sorted(options)}: {exc}") from None
    try:
        act = make_act(venv)
        with episode_progress(episodes, f"eval {Path(policy).name}", progress) as advance:
            table = run_episodes(venv, act, episodes, seed, advance=advance)
    finally:
        venv.close()
    summary = summarize(table, seed=seed)
    summary.update(policy=policy, env=env_id, scenario=scenario or "random", seed=seed)
    return summary, table


# ---------------------------------------------------------------------- caching (benchmark)
def save_table(path: Path, summary: dict, table: EpisodeTable) -> None:
    """Write an evaluation (summary and per-episode table) atomically to ``path`` (.npz)."""
    from findpath_env.records import atomic_path

    fields = {f: getattr(table, f) for f in EpisodeTable.__dataclass_fields__
              if f != "clearance_names"}
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:  # to a handle: np.savez appends no ".npz" to the name
            np.savez(fh, **fields, clearance_names=np.array(table.clearance_names),
                     summary=np.array(json.dumps(summary)))


def load_table(path: Path) -> tuple[dict, EpisodeTable]:
    with np.load(path) as data:
        fields = {f: data[f] for f in EpisodeTable.__dataclass_fields__ if f != "clearance_names"}
        table = EpisodeTable(**fields, clearance_names=tuple(str(x) for x in data["clearance_names"]))
        return json.loads(str(data["summary"])), table


# ---------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", default="expert",
                        help="expert, expert-zoh, a model .zip ('findpath train' or any SB3 zip), "
                             "an SB3 policy.save() file or an rl-baselines3-zoo run folder")
    parser.add_argument("--algo", default=None,
                        help="algorithm of a plain SB3 zip (default: detected from the file)")
    parser.add_argument("--trust-pickle", action="store_true",
                        help="allow un-pickling parts of the model file that cannot be rebuilt "
                             "from its JSON (runs code from the file: only for files you trust)")
    parser.add_argument("--no-progress-bar", action="store_true")
    parser.add_argument("--env", default=None,
                        help="env id (default: a model's own env; FindPath2Arm-v0 for the expert)")
    parser.add_argument("--scenario", default=None, help="random (default), exampleN or a YAML path")
    parser.add_argument("--env-kwargs", nargs="+", metavar="K=V", default=None,
                        help="env options, values read as YAML (FindPathNPoint-v0: num_objects=3)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--n-envs", type=int, default=None, help=f"sub-envs (default min(episodes, {MAX_ENVS}))")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    from agents.envs import check_env_id

    if args.env is None:  # a model knows its env; the expert defaults to the arms
        if is_model_path(args.policy):
            args.env = describe_model(args.policy, args.algo, args.trust_pickle)[1]["env"]
            if args.env is None:
                raise UserError(f"--policy {args.policy!r} does not name its env; pass --env")
        else:
            args.env = "FindPath2Arm-v0"
    check_env_id(args.env)
    env_kwargs = parse_key_values(getattr(args, "env_kwargs", None), "--env-kwargs")
    summary, _ = evaluate(args.policy, args.env, args.scenario, args.episodes, args.seed,
                          args.n_envs, args.device, args.algo, args.trust_pickle,
                          progress=not args.no_progress_bar, env_kwargs=env_kwargs)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        from agents.metrics import format_summary

        print(f"{args.policy} on {args.env} ({summary['scenario']}), seed {args.seed}")
        print(format_summary(summary))
    return 0
