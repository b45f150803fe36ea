"""What ``findpath benchmark`` and ``findpath tune`` share on Ray Tune: Ray start-up, threads,
``Tuner.restore``.

Both run their trials as Ray Tune trials (``pip install 'findpath[sweep]'``):

* :func:`ray_session` starts a local Ray inside the process (``num_cpus`` = the machine's cores,
  no dashboard, workers' output not forwarded) or joins a cluster (``--address auto`` /
  ``HOST:PORT`` / ``ray://HOST:PORT``) after checking within :data:`REACH_TIMEOUT_S` that the
  address answers, so that a wrong address is an error, not Ray's minutes of retrying;
* every trial takes one CPU and runs torch, numba and OpenMP on one thread
  (:data:`TRIAL_ENV`, :func:`limit_threads`): ``num_cpus`` trials fill the machine without
  oversubscribing it;
* a sweep directory (claimed by :func:`agents.sweeps.sweep_dir.claim_sweep_dir`) resumes when
  the same command reruns (``Tuner.restore``: finished trials are kept, unfinished ones restart
  from their last checkpoint, :func:`fit_or_restore`); a Tune directory without a readable
  experiment is refused untouched (:func:`restorable_experiment`).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from pathlib import Path
from typing import Any, Callable, Iterator

from agents.training.loop import one_thread
from agents.user_input import UserError

#: the one-line hint when Ray Tune / Optuna are missing
SWEEP_EXTRA_HINT = "pip install 'findpath[sweep]'"
#: seconds to wait for a cluster address to accept a connection
REACH_TIMEOUT_S = 10.0
#: environment of every trial's worker process: one thread each for torch (OpenMP), MKL, numba
TRIAL_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
#: seconds between Tune's experiment-state snapshots (its default grows to >= 10 s): a killed
#: driver then loses at most this much bookkeeping; the state is a few kB
EXPERIMENT_STATE_PERIOD_S = "2"


def require_sweep(command: str, optuna: bool = False) -> None:
    """A one-line :class:`UserError` unless Ray Tune (and Optuna, if asked) can be imported."""
    try:
        import ray.tune  # noqa: F401
        if optuna:
            import optuna as _optuna  # noqa: F401
            import rl_zoo3.hyperparams_opt  # noqa: F401
    except ImportError as exc:
        raise UserError(f"findpath {command} needs the 'sweep' extra ({exc.name} is missing): "
                        f"{SWEEP_EXTRA_HINT}") from None


def limit_threads() -> None:
    """One thread for torch, numba and OpenMP in this process (a trial's worker, or the
    command's own process for an in-process search). numba's count is set by call
    (``one_thread``), not by ``NUMBA_NUM_THREADS``: numba refuses a changed variable at its next
    compilation once its thread pool runs, which in-process trials would trigger."""
    os.environ.update({k: v for k, v in TRIAL_ENV.items() if k != "NUMBA_NUM_THREADS"})
    one_thread()


# ---------------------------------------------------------------------- Ray
def add_address_argument(parser) -> None:
    """The ``--address`` flag of both sweeps."""
    parser.add_argument("--address", default=None,
                        help="Ray cluster to join: auto, HOST:PORT or ray://HOST:PORT "
                             "(default: a local Ray with this machine's cores)")


def _host_port(address: str) -> tuple[str, int]:
    """``(host, port)`` of ``HOST:PORT`` or ``ray://HOST:PORT``; a :class:`UserError` otherwise."""
    bare = address.removeprefix("ray://")
    host, sep, port = bare.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--address must be 'auto', HOST:PORT or ray://HOST:PORT, got {address!r}")
    return host, int(port)


def check_address(address: str) -> str:
    """The ``ray.init`` address of ``--address``, after checking that it accepts a TCP
    connection within :data:`REACH_TIMEOUT_S` (a :class:`UserError` naming it otherwise)."""
    if address == "auto":
        from ray._private.services import canonicalize_bootstrap_address_or_die

        try:
            target = canonicalize_bootstrap_address_or_die("auto")
        except ConnectionError as exc:
            raise UserError(f"--address auto: no running Ray cluster found ({exc}); start one "
                            "with 'ray start --head' or omit --address for a local Ray") from None
    else:
        target = address
    host, port = _host_port(target)
    try:
        with socket.create_connection((host, port), timeout=REACH_TIMEOUT_S):
            pass
    except OSError as exc:
        raise UserError(f"--address {address}: cannot reach a Ray cluster at {host}:{port} "
                        f"({exc.strerror or exc}); start one with 'ray start --head' or omit "
                        "--address for a local Ray") from None
    return address


@contextlib.contextmanager
def ray_session(address: str | None) -> Iterator[None]:
    """Ray for the duration of the block: a local Ray with the machine's cores (``address``
    None) or the cluster at ``address`` (checked first). A Ray already initialised in this
    process (a caller's, a test fixture's) is used as it is and left running."""
    import ray

    if address is not None:
        address = check_address(address)
    if ray.is_initialized():
        yield
        return
    options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                               "logging_level": "WARNING",
                               "runtime_env": {"env_vars": dict(TRIAL_ENV)}}
    if address is None:
        ray.init(num_cpus=os.cpu_count(), **options)
    else:
        ray.init(address=address, **options)
    try:
        yield
    finally:
        ray.shutdown()


def progress_reporter(parameter_columns: list[str], metric_columns: dict[str, str]):
    """Tune's table of trials (status, parameters, latest metrics), printed as it runs."""
    from ray.tune import CLIReporter

    return CLIReporter(parameter_columns=parameter_columns, metric_columns=metric_columns,
                       max_report_frequency=10, sort_by_metric=False)


def restorable_experiment(tune_dir: Path, resuming: bool) -> bool:
    """Whether ``tune_dir`` holds a Tune experiment to restore (checked before Ray starts): a
    :class:`UserError`, nothing touched, if it holds Tune files but no readable experiment."""
    from ray import tune

    # Tune's own files (its hidden storage marker aside): state, trial directories
    written = [p for p in tune_dir.iterdir() if not p.name.startswith(".")] \
        if tune_dir.is_dir() else []
    if not written:
        return False  # fresh, or killed before Tune wrote anything: nothing to keep
    states = sorted(tune_dir.glob("experiment_state-*.json"))
    try:
        readable = resuming and tune.Tuner.can_restore(str(tune_dir)) and bool(states) and \
            isinstance(json.loads(states[-1].read_text()), dict)
    except (ValueError, UnicodeDecodeError):
        readable = False
    if not readable:
        raise UserError(f"{str(tune_dir)!r} holds Tune files but no readable experiment state "
                        "(corrupt sweep?), left untouched: remove the sweep directory or choose "
                        "another")
    return True


def fit_or_restore(tune_dir: Path, restorable: bool, trainable: Any,
                   make_tuner: Callable[[], Any]):
    """``Tuner.fit()`` of a fresh experiment in ``tune_dir`` (``make_tuner()``), or of the one
    restored from it (``restorable``, :func:`restorable_experiment`): finished trials kept,
    unfinished and errored ones resumed from their last checkpoint. The ``ResultGrid``."""
    from ray import tune

    os.environ.setdefault("TUNE_GLOBAL_CHECKPOINT_S", EXPERIMENT_STATE_PERIOD_S)
    # a snapshot per trial checkpoint is what keeps a killed sweep's state consistent: no warning
    os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
    # Tune's newer console output ignores custom progress reporters (the CLIReporter table)
    os.environ["RAY_AIR_NEW_OUTPUT"] = "0"
    if restorable:
        try:
            tuner = tune.Tuner.restore(str(tune_dir), trainable, resume_unfinished=True,
                                       resume_errored=True)
        except Exception as exc:  # noqa: BLE001  (whatever a damaged state file raises)
            raise UserError(f"cannot resume the Tune experiment in {str(tune_dir)!r} (corrupt?): "
                            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                            ) from None
    else:
        tuner = make_tuner()
    return tuner.fit()
