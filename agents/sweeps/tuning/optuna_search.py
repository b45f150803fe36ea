"""``findpath tune --no-ray``: the trials one after another in this process, through Optuna's own
study in ``<out>/optuna.db`` (TPE, seeded; ``SuccessiveHalvingPruner``), with a table of the
trials redrawn as they run; resumes when rerun.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.live import Live
from rich.table import Table

from agents.sweeps.ray_session import limit_threads
from agents.sweeps.tuning.results import record
from agents.sweeps.tuning.space import trial_block
from agents.sweeps.tuning.trial import METRIC, REDUCTION_FACTOR, run_tune_trial
from agents.user_input import UserError


#: the Optuna study's name in ``<out>/optuna.db``
STUDY_NAME = "findpath-tune"


class ProgressTable:
    """A rich table of the trials of an Optuna study, redrawn as results come in."""

    def __init__(self, columns: list[str]):
        self.columns, self.rows = columns, {}
        # a log file or pipe has no width: a wide one rather than rich's 80 columns of ellipses
        console = Console() if sys.stdout.isatty() else Console(width=150)
        self.live = Live(self._render(), refresh_per_second=2, console=console)

    def _render(self):
        table = Table(title="findpath tune (Optuna)")
        for name in ("trial", "state", "steps", "success", "reward", *self.columns):
            table.add_column(name)
        for number, row in sorted(self.rows.items()):
            table.add_row(str(number), row["state"], str(row.get("timesteps", "")),
                          _fmt(row.get(METRIC)), _fmt(row.get("mean_reward")),
                          *(_fmt(row["params"].get(c)) for c in self.columns))
        return table

    def update(self, number: int, **values) -> None:
        self.rows.setdefault(number, {"state": "RUNNING", "params": {}}).update(values)
        self.live.update(self._render())


def _fmt(value) -> str:
    if value is None:
        return ""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def tune_with_optuna(settings: dict[str, Any], out: Path, trials: int,
                     columns: list[str]) -> list[dict[str, Any]]:
    """All trials in this process, through an Optuna study in ``<out>/optuna.db``; records."""
    import optuna

    limit_threads()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.create_study(
            study_name=STUDY_NAME, storage=f"sqlite:///{out.resolve() / 'optuna.db'}",
            load_if_exists=True, direction="maximize",
            sampler=optuna.samplers.TPESampler(seed=settings["seed"]),
            pruner=optuna.pruners.SuccessiveHalvingPruner(
                min_resource=settings["eval_freq"], reduction_factor=REDUCTION_FACTOR))
    except Exception as exc:  # noqa: BLE001  (whatever a damaged database raises)
        raise UserError(f"cannot open the Optuna study in {str(out / 'optuna.db')!r} (corrupt?): "
                        f"{str(exc).splitlines()[0]}") from None
    table = ProgressTable(columns)
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED,
                optuna.trial.TrialState.FAIL)

    def objective(trial) -> float:
        block = trial_block(settings, trial)
        latest: dict[str, Any] = {}
        table.update(trial.number, params=dict(trial.params))

        def on_evaluation(timesteps: int, success_rate: float, mean_reward: float) -> None:
            latest.update(timesteps=timesteps, success_rate=success_rate, mean_reward=mean_reward)
            trial.set_user_attr("timesteps", timesteps)
            trial.set_user_attr("mean_reward", mean_reward)
            table.update(trial.number, **latest)
            trial.report(success_rate, timesteps)
            if trial.should_prune():
                raise optuna.TrialPruned()

        run_tune_trial(settings, block, on_evaluation)
        return latest[METRIC]

    def finished_trial(study, trial) -> None:
        table.update(trial.number, state=trial.state.name)

    done = 0
    for t in study.get_trials(deepcopy=False):  # an earlier invocation's trials (resume)
        done += t.state in finished
        table.update(t.number, state=t.state.name, params=dict(t.params),
                     timesteps=t.user_attrs.get("timesteps"), mean_reward=t.user_attrs.get("mean_reward"),
                     **{METRIC: t.value})
    with table.live:
        study.optimize(objective, n_trials=max(trials - done, 0), catch=(UserError, ValueError),
                       callbacks=[finished_trial])
    print()
    records = []
    for t in study.get_trials(deepcopy=False):
        latest = {"timesteps": t.user_attrs.get("timesteps"), "mean_reward": t.user_attrs.get("mean_reward"),
                  METRIC: t.value if t.value is not None else
                  (t.intermediate_values[max(t.intermediate_values)] if t.intermediate_values else None)}
        records.append(record(t.number, t.state.name, dict(t.params), latest))
    return records
