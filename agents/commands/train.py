"""The ``findpath train`` subcommand: its arguments, and the dispatch of ``--algo`` to SB3 training
(:mod:`agents.training`) or to learning from the expert (:mod:`agents.imitation`, ``bc``,
``dagger``, ``bc-ppo``). A module of its own because both of those import :mod:`agents.training`:
the command that chooses between them sits above both (no import cycle).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from agents import imitation
from agents.model_io import TRAIN_ALGOS
from agents.training.configure import build_config, read_config, write_config
from agents.training.hyperparams import IMITATION_ALGOS
from agents.training.loop import train
from agents.training.sb3_env import env_options
from agents.user_input import UserError, output_dir


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algo", default="ppo",
                        help=f"one of {', '.join(TRAIN_ALGOS + IMITATION_ALGOS)} (sbx-*: SBX on "
                             "JAX, the 'sbx' extra; the last three learn from the expert: "
                             "agents/imitation.py)")
    parser.add_argument("--demos", default=None,
                        help="bc/dagger/bc-ppo: Minari dataset of 'findpath demos' (default: "
                             "collect demo_episodes expert episodes into OUT/demos)")
    parser.add_argument("--env", default="FindPath2Arm-v0", help="env id")
    parser.add_argument("--scenario", default=None, help="random (default), exampleN or a YAML path")
    parser.add_argument("-n", "--timesteps", type=int, default=None, help="overrides n_timesteps")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-envs", type=int, default=None, help="overrides n_envs")
    parser.add_argument("--out", default=None, help="output directory (default runs/<algo>_<env>_<seed>)")
    parser.add_argument("--hyperparams", nargs="+", metavar="K=V", help="override hyperparameters")
    parser.add_argument("--env-kwargs", nargs="+", metavar="K=V", default=None,
                        help="env options, values read as YAML (FindPathNPoint-v0: num_objects=4 "
                             "dim=3); recorded in config.yml and the model, over the block's env_kwargs")
    parser.add_argument("--conf-file", default=None, help="hyperparameter YAML (default configs/hyperparams/<algo>.yml)")
    parser.add_argument("--eval-freq", type=int, default=10_000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--save-freq", type=int, default=None, help="env steps between checkpoints")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--residual", action="store_true", help="learn a residual on the expert")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out from its last checkpoint (-n extends it)")
    parser.add_argument("--no-progress-bar", action="store_true")
    parser.add_argument("--trust-pickle", action="store_true",
                        help="--resume: allow a checkpoint of an older findpath, which kept "
                             "pickles (runs code from them: only for your own runs)")


def train_namespace(**values: Any) -> argparse.Namespace:
    """``findpath train``'s arguments: its parser's defaults, then ``values``."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args([])
    for key, value in values.items():
        if not hasattr(args, key):
            raise KeyError(f"findpath train has no argument {key!r}")
        setattr(args, key, value)
    return args


def run(args: argparse.Namespace) -> int:
    if args.algo in IMITATION_ALGOS and not args.resume:
        return imitation.run(args)
    if args.demos is not None:
        raise UserError(f"--demos is for --algo {'/'.join(IMITATION_ALGOS)}, not {args.algo}")
    if args.resume:
        if not args.out:
            raise UserError("--resume needs --out DIR of the run to continue")
        out = Path(args.out)
        config = read_config(out)
        if args.timesteps:
            config = config.replace(n_timesteps=int(args.timesteps))
            write_config(config, out)
    else:
        config = build_config(args)
        tag = ("r" if config.residual else "") + config.algo
        out = Path(args.out or f"runs/{tag}_{config.env}_{config.seed}")
        if (out / "checkpoint.json").exists():
            raise UserError(f"{str(out)!r} already holds a run; use --resume or another --out")
        out = output_dir(out)
        write_config(config, out)
    if config.hyperparams.get("train_env_kwargs"):
        # say it: the training envs are not the env the model is selected and scored on
        deployed = env_options(config, deployed=True) or "the env defaults"
        print(f"training envs: {config.hyperparams['train_env_kwargs']} (train_env_kwargs); "
              f"the EvalCallback and the model: {deployed}")
    model = train(config, out, resume=args.resume, progress_bar=not args.no_progress_bar,
                  trust_pickle=args.trust_pickle)
    print(f"trained {config.algo} on {config.env} for {model.num_timesteps} steps -> {out}")
    return 0
