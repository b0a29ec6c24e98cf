"""``python -m twolink_ve.baselines {train,compare,report}``."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import sys
from typing import Any

from twolink_ve import TwoLinkError
from twolink_ve._args import DEFAULTS, cli_integer, cli_positive
from twolink_ve.baselines import missing_extra
from twolink_ve.baselines.hyperparams import ALGOS

#: Env kwargs kept as text even when they look like numbers (a genome's leading zeros).
TEXT_KWARGS = ("genome", "observe", "obs_mode", "actions", "integrator")


def env_kwarg(text: str) -> tuple[str, Any]:
    """``key:value`` (RL-Zoo's form); the value is a Python literal (``(0.4, 0.5)``, ``1e-3``)
    or, if it is not one, text."""
    key, sep, value = text.partition(":")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"invalid env kwarg {text!r}: expected key:value")
    if key in TEXT_KWARGS:
        return key, value
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def key_value(convert: Any, form: str) -> Any:
    """An argparse type for ``KEY=VALUE`` with ``convert(VALUE)``; ``form`` is the message's
    expected form."""

    def parse(text: str) -> tuple[str, Any]:
        key, sep, value = text.partition("=")
        try:
            if not sep:
                raise ValueError
            return key, convert(value)
        except (ValueError, argparse.ArgumentTypeError):
            raise argparse.ArgumentTypeError(f"invalid {text!r}: expected {form}") from None

    return parse


learner_seconds = key_value(float, "LEARNER=SECONDS, e.g. dqn=1000")
cell_seeds = key_value(
    cli_positive, "ROW=SEEDS or BODY:ROW=SEEDS with SEEDS >= 1, e.g. ppo=10 or bare:ppo=10"
)


def parser() -> argparse.ArgumentParser:
    from twolink_ve.baselines.compare import LEARNERS

    p = argparse.ArgumentParser(
        prog="python -m twolink_ve.baselines",
        description="Stable-Baselines3 baselines on TwoLinkVE-v0 and the comparison with "
        "the paper's native Q-learner.",
    )
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train one SB3 agent")
    t.add_argument("--algo", required=True, choices=ALGOS)
    t.add_argument(
        "--env-kwargs",
        nargs="*",
        type=env_kwarg,
        metavar="KEY:VALUE",
        help="TwoLinkVE-v0 arguments, e.g. genome:0017845 or stiffness:(0.4,0.5) "
        "damping:(0.7,0.8) (the hyperparameter file's env_kwargs are the defaults)",
    )
    t.add_argument("--timesteps", type=cli_positive, help="env-step budget (default: the file's)")
    t.add_argument("--seed", type=cli_integer)
    t.add_argument("--out", help="parent of the run folder (default: runs)")
    t.add_argument(
        "--body",
        help="the body's name, kept with the run; selects the TwoLinkVE-v0:<body> section "
        "of the hyperparameters if the file has one",
    )
    t.add_argument("--hyperparams", metavar="DIR", help="folder of <algo>.yml files")
    t.add_argument("--n-envs", type=cli_positive, help="sub-envs (default: the file's n_envs)")
    t.add_argument("--eval-freq", type=cli_integer, help="env steps (0: at the end only)")
    t.add_argument("--eval-episodes", type=cli_positive)
    t.add_argument("--tensorboard", action="store_true", help="TensorBoard logs in RUN/tb")
    t.add_argument("--vec-env", choices=("native", "dummy"))
    t.add_argument("--torch-threads", type=cli_positive)

    c = sub.add_parser("compare", help="learners x bodies x seeds on one budget")
    budget = c.add_mutually_exclusive_group(required=True)
    budget.add_argument("--budget", type=cli_positive, help="env steps (of 1 ms) per run")
    budget.add_argument(
        "--arm-time", type=float, metavar="S", help="seconds of arm time per run on the bare arm"
    )
    c.add_argument(
        "--arm-time-for",
        nargs="*",
        type=learner_seconds,
        metavar="LEARNER=S",
        help="a learner's own arm time on the bare arm, e.g. dqn=1000 sac=1000",
    )
    c.add_argument(
        "--evolved-arm-time", type=float, metavar="S", help="arm time per run on evolved bodies"
    )
    c.add_argument(
        "--frame-skips",
        nargs="+",
        type=cli_positive,
        metavar="K",
        help="the deep learners' control steps in 1 ms steps, e.g. 1 10 (default: 1)",
    )
    c.add_argument("--seeds", type=cli_positive, help="seeds per cell (default 3)")
    c.add_argument(
        "--seeds-for",
        nargs="*",
        type=cell_seeds,
        metavar="[BODY:]ROW=N",
        help="more seeds where the intervals ask for them, e.g. bare:ppo=10 qlearning=20; "
        "a finished folder resumed with more seeds runs only the new ones",
    )
    c.add_argument(
        "--jobs",
        type=cli_positive,
        default=1,
        help="cells run at once, one process each (default 1)",
    )
    c.add_argument("--out", required=True, help="compare folder (resumed if it exists)")
    c.add_argument(
        "--evolve-run",
        metavar="DIR",
        help="evolve run folder whose best.json gives the third body "
        "(default: the paper's best, 0007845, then not run twice)",
    )
    c.add_argument("--learners", nargs="+", choices=LEARNERS)
    c.add_argument("--hyperparams", metavar="DIR", help="folder of <algo>.yml files")
    c.add_argument("--eval-freq", type=cli_integer, help="env steps (default: budget/5)")
    c.add_argument("--points", type=cli_positive, help="points per learning curve")
    c.add_argument(
        "--max-time",
        type=float,
        default=DEFAULTS["max_time"],
        help="trial length T_max in s (default %(default)s)",
    )

    r = sub.add_parser("report", help="rewrite report.md and the plot of a compare folder")
    r.add_argument("out")
    return p


def _config(cls: Any, args: argparse.Namespace) -> Any:
    """The config dataclass ``cls`` from the flags named as its fields, a flag not given
    taking the field's default (the one statement of it); a flag given as a list becomes the
    field's dict (of ``KEY=VALUE`` pairs) or tuple."""
    given = {}
    for f in dataclasses.fields(cls):
        v = getattr(args, f.name, None)
        if isinstance(v, list):
            v = dict(v) if str(f.type).startswith("dict") else tuple(v)
        if v is not None:
            given[f.name] = v
    return cls(**given)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        if args.command == "train":
            from twolink_ve.baselines.train import TrainConfig, prepare, run

            run(prepare(_config(TrainConfig, args)))
        elif args.command == "compare":
            from twolink_ve.baselines.compare import CompareConfig, prepare, run

            plan = prepare(_config(CompareConfig, args))
            print(f"report: {run(plan, jobs=args.jobs)}", file=sys.stderr)
        else:
            from twolink_ve.baselines.report import write

            print(f"report: {write(args.out)}", file=sys.stderr)
    except ModuleNotFoundError as e:
        hint = missing_extra(e, args.command)
        if hint is None:
            raise
        print(f"error: {hint}", file=sys.stderr)
        return 2
    except (TwoLinkError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        # An OSError is a failure of the run, not of its arguments (those are checked before
        # any work): a full disk, a folder removed meanwhile.
        return 1 if isinstance(e, OSError) else 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
