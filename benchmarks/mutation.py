"""Mutation testing (mutmut) of the modules that carry headline numbers, one module at a time.

    python benchmarks/mutation.py                      # every module (hours on 2 busy cores)
    python benchmarks/mutation.py evaluate reproduce   # some of them
    python benchmarks/mutation.py --resume pettingzoo  # go on where a stopped run ended
    python benchmarks/mutation.py --rerun-survivors pettingzoo   # after adding tests

For each module, in a scratch copy of the checkout's files (tracked and untracked, not ignored;
the checkout itself is untouched), ``[tool.mutmut]`` of ``pyproject.toml`` is narrowed to that
module and the test files that exercise it (a mutant runs only the selected tests that call the
mutated function, fastest first, stopping at the first failure), and ``mutmut run --max-children
1`` runs under ``nice`` with one thread. ``--resume`` keeps an existing scratch copy and the
verdicts mutmut saved there, and runs only the selected mutants that have none yet. Where a module mixes the functions that compute its
numbers with plotting, argparse or file-format code, only the listed functions are mutated
(mutmut's own mutant-name filter; results/mutation_report.md says which and why). Prints one
score row per module and the surviving mutants; ``mutmut show NAME`` in the scratch directory
(printed) shows a survivor's diff. The report is results/mutation_report.md.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Target:
    """One module to mutate: its path, the tests that exercise it, and (None: all) the functions
    and methods (``name`` or ``Class.method``, ``*`` allowed) whose mutants are run."""

    path: str
    tests: tuple[str, ...]
    functions: tuple[str, ...] | None = None
    #: mutmut's process_isolation ("fork": its default)
    isolation: str = "fork"
    #: mutmut's timeout_multiplier (None: its default, 15): a mutant is stopped after
    #: ``2 * multiplier * (its tests' time + 1 s)`` of CPU time, and counted killed
    timeout_multiplier: float | None = None

    @property
    def dotted(self) -> str:
        return self.path.removesuffix(".py").replace("/", ".")

    def patterns(self) -> list[str]:
        """mutmut mutant-name patterns of :attr:`functions`."""
        if self.functions is None:
            return [f"{self.dotted}.*"]
        return [f"{self.dotted}.x" + ("ǁ" + name.replace(".", "ǁ") if "." in name else "_" + name)
                + "__mutmut_*" for name in self.functions]


TARGETS: dict[str, Target] = {
    "metrics": Target("agents/metrics.py", ("tests/test_metrics.py",)),
    # findpath eval: the episode loop, what it feeds the metrics (control, distances, radii,
    # times), the expert policies, the seeds and the cached tables; not the model-file readers
    # (tests/test_safe_load.py, test_zoo.py), the argparse help or the CLI's printing
    "evaluate": Target("agents/evaluate.py",
                       ("tests/test_evaluate.py", "tests/test_mutation_pins_evaluate.py",
                        "tests/test_safe_load.py", "tests/test_npoint_agents.py"),
                       ("is_model_path", "load_policy", "_view", "run_episodes",
                        "evaluate", "save_table", "load_table"),
                       # a mutant that never ends an episode loops until its time limit: at
                       # mutmut's 15 that is 10 minutes a mutant here; at 4, about 3 (a surviving
                       # mutant runs its tests once, in about their measured time)
                       timeout_multiplier=4.0),
    # the zero-initialised actor and the critic warm-up, and the training residual wiring as far
    # as mutmut can target it (it mutates whole functions): the env options of the residual mode
    "residual": Target("agents/residual.py",
                       ("tests/test_residual.py", "tests/test_mutation_pins_residual.py",
                        "tests/test_train.py::test_residual_training_starts_at_the_expert",
                        "tests/test_train.py::test_residual_training_records_its_mode"),
                       None),
    # the reproduction's findings and their verdicts ("confirmed", above / below, who arrives
    # first). Not its simulations, per-example summaries, figures or prose: tests/test_reproduce.py
    # checks those through one whole reproduction (a module fixture, 20-40 s here), which mutmut
    # would rerun for every mutant; the tests selected here feed the findings hand-made runs
    "reproduce": Target("agents/reproduce/findings.py",
                        ("tests/test_reproduce.py::test_verdicts_follow_the_evidence",
                         "tests/test_mutation_pins_reproduce.py"),
                        ("_shift", "_close", "finding_zoh", "_passes_T2", "_ex2_record",
                         "finding_ex2", "finding_ex3_saturation", "finding_ex4_gap",
                         "finding_domain", "verdict"),
                        # forked straight from mutmut's process, every worker of this module is
                        # SIGTERMed as its first test starts (mutmut 3.10; cause not found); the
                        # fork server's workers are not
                        isolation="forkserver"),
    # the arrival times the findings read (first passage within the arrival tolerance)
    "reproduce-simulate": Target("agents/reproduce/simulate.py",
                                 ("tests/test_reproduce.py::test_verdicts_follow_the_evidence",
                                  "tests/test_mutation_pins_reproduce.py"),
                                 ("Trajectory.arrival_times", "first_times"),
                                 isolation="forkserver"),
    # the PettingZoo per-agent reward, terminations and step
    "pettingzoo": Target("findpath_env/pettingzoo/base.py",
                         ("tests/test_pettingzoo.py", "tests/test_mutation_pins_pettingzoo.py",
                          "tests/test_npoint_pettingzoo.py",
                          "tests/test_bad_input.py::test_bad_pettingzoo_constructor_arguments",
                          "tests/test_bad_input.py::test_pettingzoo_bad_action_dicts",
                          "tests/test_bad_input.py::test_pettingzoo_bad_reset_state")),
}
#: the residual wiring of training (agents/training/sb3_env.py), mutated with the residual target
RESIDUAL_WIRING = Target("agents/training/sb3_env.py", (), ("env_options",))


def _narrow(pyproject: str, only_mutate: list[str], tests: tuple[str, ...],
            isolation: str = "fork", timeout_multiplier: float | None = None) -> str:
    """``pyproject`` with ``[tool.mutmut]``'s ``only_mutate``, test selection, process
    isolation and (if given) timeout multiplier replaced."""
    pyproject, n1 = re.subn(r"only_mutate = \[.*?\n\]", "only_mutate = " + json.dumps(only_mutate),
                            pyproject, flags=re.S)
    pyproject, n2 = re.subn(r"pytest_add_cli_args_test_selection = \[.*?\]",
                            "pytest_add_cli_args_test_selection = " + json.dumps(list(tests)),
                            pyproject, flags=re.S)
    if (n1, n2) != (1, 1):
        raise SystemExit("pyproject.toml: [tool.mutmut] has no only_mutate / test selection list")
    extra = f"process_isolation = {json.dumps(isolation)}\n"
    if timeout_multiplier is not None:
        extra += f"timeout_multiplier = {float(timeout_multiplier)}\n"
    return pyproject.replace("[tool.mutmut]\n", "[tool.mutmut]\n" + extra, 1)


def scratch_copy(name: str, target: Target, root: Path, keep_verdicts: bool = False) -> Path:
    """A copy of the checkout's files under ``root / name`` with the narrowed config: fresh, or
    (``keep_verdicts``) written over an earlier copy whose ``mutants/`` (mutmut's mutants and
    verdicts) is kept; mutmut then regenerates the mutants of the functions that changed."""
    work = root / name
    if not keep_verdicts:
        shutil.rmtree(work, ignore_errors=True)
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=REPO,
                           check=True, capture_output=True, text=True).stdout.split("\0")
    for rel in filter(None, files):
        if (REPO / rel).is_file():
            (work / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / rel, work / rel)
    write_config(name, target, work)
    return work


def write_config(name: str, target: Target, work: Path) -> None:
    """The scratch copy's ``pyproject.toml``: the checkout's, narrowed to ``target``."""
    paths = [target.path] + ([RESIDUAL_WIRING.path] if name == "residual" else [])
    (work / "pyproject.toml").write_text(_narrow((REPO / "pyproject.toml").read_text(), paths,
                                                 target.tests, target.isolation,
                                                 target.timeout_multiplier))


def score(work: Path, targets: list[Target]) -> tuple[Counter, list[str]]:
    """``(counts by status, surviving mutant names)`` of the selected mutants, from mutmut's own
    result files (:func:`verdicts`); ``killed`` includes timeouts."""
    from mutmut.stats import status_by_exit_code

    found = verdicts(work, targets)
    if found is None:
        raise SystemExit(f"{work}: mutmut generated no mutants; see {work / 'mutmut.log'}")
    counts: Counter = Counter()
    survivors = []
    for key, code in sorted(found.items()):
        status = status_by_exit_code[code]
        status = "killed" if status == "timeout" else status
        counts[status] += 1
        if status == "survived":
            survivors.append(key)
    return counts, survivors


def verdicts(work: Path, targets: list[Target]) -> dict[str, int | None] | None:
    """mutmut's exit code (None: not checked yet) of each selected mutant of an earlier run in
    ``work`` (mutmut saves one after each mutant), or None if that run did not generate them."""
    from fnmatch import fnmatch

    found = {}
    for target in targets:
        meta = work / "mutants" / (target.path + ".meta")
        if not meta.exists():
            return None
        found.update({key: code for key, code in json.loads(meta.read_text())["exit_code_by_key"].items()
                      if any(fnmatch(key, p) for p in target.patterns())})
    return found


def _mutmut(work: Path, names: list[str], niceness: int) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    with open(work / "mutmut.log", "a") as log:
        subprocess.run(["nice", "-n", str(niceness), sys.executable, "-m", "mutmut", "run",
                        "--max-children", "1", *names], cwd=work, env=env, check=False,
                       stdout=log, stderr=log)


def run(name: str, root: Path, mode: str = "fresh", niceness: int = 19) -> tuple[Counter, list[str]]:
    """Mutate module ``name`` in ``root / name``. ``mode``: ``fresh`` (a new copy, every
    mutant), ``resume`` (the earlier copy as it is, only the mutants without a verdict) or
    ``survivors`` (the checkout's files copied over the earlier copy, e.g. new tests; then its
    survivors, the mutants without a verdict and those of the functions that changed)."""
    from mutmut.stats import status_by_exit_code

    target = TARGETS[name]
    targets = [target] + ([RESIDUAL_WIRING] if name == "residual" else [])
    work = root / name
    earlier = verdicts(work, targets) if mode != "fresh" and work.is_dir() else None
    if earlier is None:
        work = scratch_copy(name, target, root)
        _mutmut(work, [p for t in targets for p in t.patterns()], niceness)
        return score(work, targets)
    # mutmut re-runs every mutant it is given by name and keeps the verdicts of the others
    if mode == "survivors":
        scratch_copy(name, target, root, keep_verdicts=True)
        names = [k for k, code in earlier.items()
                 if code is None or status_by_exit_code[code] == "survived"]
    else:  # the same copy; only its mutmut settings follow the script (e.g. a new time limit)
        write_config(name, target, work)
        names = [k for k, code in earlier.items() if code is None]
    if names:
        _mutmut(work, names, niceness)
    # mutmut resets (to None) the verdicts of functions whose source changed: check them too
    left = [k for k, code in (verdicts(work, targets) or {}).items() if code is None]
    if left:
        _mutmut(work, left, niceness)
    return score(work, targets)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"some of {list(TARGETS)} (default: all)")
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/findpath-mutation"),
                        help="scratch copies go in WORKDIR/MODULE (replaced unless --resume)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="keep WORKDIR/MODULE from a stopped run and check only the mutants it "
                           "has no verdict for (the scratch copy is not refreshed: resume only a "
                           "run of the same checkout)")
    mode.add_argument("--rerun-survivors", action="store_true",
                      help="copy the checkout (new tests) over WORKDIR/MODULE, keep its verdicts "
                           "and check its survivors, its unchecked mutants and those of changed "
                           "functions again (a test added can only kill more mutants)")
    parser.add_argument("--nice", type=int, default=19, choices=range(0, 20), metavar="0..19",
                        help="niceness of mutmut's process (default 19: training runs first)")
    args = parser.parse_args()
    unknown = sorted(set(args.modules) - set(TARGETS))
    if unknown:
        parser.error(f"unknown module(s) {unknown}; choose from {list(TARGETS)}")
    print("| module | mutants | killed | survived | no tests | not checked | score |\n"
          "|---|---|---|---|---|---|---|")
    found = {}
    for name in args.modules or list(TARGETS):
        mode = "resume" if args.resume else "survivors" if args.rerun_survivors else "fresh"
        counts, survivors = run(name, args.workdir, mode, args.nice)
        checked = counts["killed"] + counts["survived"] + counts["no tests"]
        found[name] = survivors
        print(f"| {TARGETS[name].path} | {sum(counts.values())} | {counts['killed']} | "
              f"{counts['survived']} | {counts['no tests']} | {counts['not checked']} | "
              f"{100 * counts['killed'] / max(checked, 1):.1f} % |", flush=True)
    for name, survivors in found.items():
        print(f"\n{name}: {len(survivors)} survivors (mutmut show NAME in {args.workdir / name})")
        print("\n".join(f"    {s}" for s in survivors))


if __name__ == "__main__":
    main()
