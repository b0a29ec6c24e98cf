"""``python -m twolink_ve.evolve`` (see :mod:`twolink_ve.evolve` and ``ABOUT``), with the
binary's exit codes: 2 for bad input (nothing written), 1 for a failure while running."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from typing import Any

from twolink_ve._args import cli_integer, cli_positive
from twolink_ve._core import TwoLinkError, evolve_command, evolve_commands, parse_run_flags
from twolink_ve.evolve._driver import drive
from twolink_ve.evolve._executors import (
    BatchLostError,
    LocalExecutor,
    RayExecutor,
    RayMissingError,
    RayUnreachableError,
    sigint,
)
from twolink_ve.trainers import Evolution, RunDir

PROG = "python -m twolink_ve.evolve"
ABOUT = (
    "Evolve the springs, dampers and Q-learner of a two-link arm (Yoshioka & Ito): the native "
    "`evolve` run, with its flags and its run folder (the README lists the files), the fitness "
    "learned in this process (--executor local) or in Ray tasks (--executor ray); the same "
    "seed gives the same generations.csv with either, on any number of workers."
)
RAY_ONLY = ("address", "task_cpus", "batches")
COMMANDS = dict(evolve_commands())


def parser() -> argparse.ArgumentParser:
    """The parser of the executors' flags alone; every other flag is the native ``evolve``'s,
    parsed by the binding (:func:`twolink_ve._core.parse_run_flags`)."""
    p = argparse.ArgumentParser(prog=PROG, add_help=False, allow_abbrev=False)
    a = p.add_argument
    a(
        "--executor",
        metavar="NAME",
        choices=("local", "ray"),
        default="local",
        help="local: in this process; ray: in Ray tasks (needs the [ray] extra) [default: local]",
    )
    a(
        "--address",
        metavar="ADDR",
        help="Ray cluster to join: `auto` (the one `ray start` runs on this machine), "
        "HOST:PORT or ray://HOST:PORT [default: a private Ray instance on this machine]",
    )
    a(
        "--task-cpus",
        metavar="N",
        type=cli_positive,
        help="CPUs (and threads) of each Ray task [default: those of the smallest node]",
    )
    a(
        "--batches",
        metavar="N",
        type=cli_positive,
        help="Ray tasks per generation [default: as many as fit on the cluster at once]",
    )
    a(
        "--max-retries",
        metavar="N",
        type=cli_integer,
        default=3,
        help="Times a Ray task whose worker died is sent again before the run stops [default: 3]",
    )
    return p


def executor_help() -> str:
    """The commands and the executors' flags, for ``--help`` after the native flags."""
    lines = [
        "Commands (the binary's, run by its code; `COMMAND --help` for their flags):",
        *(f"      {name:<19}  {about}" for name, about in COMMANDS.items()),
        "",
        "Where the fitness is computed:",
    ]
    for action in parser()._actions:
        flag = f"{action.option_strings[0]} <{action.metavar}>"
        lines.append(f"      {flag:<19}  {action.help}")
    return "\n".join(lines)


def _note(msg: str) -> None:
    """A line on stderr; a closed or full stderr (``2>&1 | head``) loses it, never the run."""
    with contextlib.suppress(OSError):
        print(msg, file=sys.stderr, flush=True)


def _error(msg: str) -> None:
    _note(f"Error: {msg}")


def _report_retries(executor: Any, say: Any) -> None:
    if executor.retries:
        say(f"retried tasks ({len(executor.retries)}):")
        for r in executor.retries:
            say(f"  {r}")


def _command(argv: list[str]) -> int:
    """Ctrl-C ends a command at once, as it ends the binary: Python's handler would wait for
    the native call to return."""
    for stream in (sys.stdout, sys.stderr):  # what Python printed comes first
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    with sigint(signal.SIG_DFL):
        return evolve_command(argv, prog=PROG)


def main(argv: list[str] | None = None) -> int:
    """Runs the command line ``argv``; returns the exit code. The binary's commands
    (``eval``, ``compare``, ``landscape``, ``help``) write to the process's stdout and stderr
    (file descriptors 1 and 2, not ``sys.stdout``), as the binary does."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and (argv[0] in COMMANDS or argv[0] == "help"):
        return _command(argv)
    try:
        args, rest = parser().parse_known_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    try:
        flags = parse_run_flags(rest, prog=PROG, about=ABOUT, after_help=executor_help())
    except TwoLinkError as e:
        _error(str(e))
        return 2
    if "exit" in flags:  # clap's own text: bad flags, --help, --version
        late = [c for c in COMMANDS if f"unexpected argument '{c}'" in flags["message"]]
        if late:  # `-q eval`: a command after flags of the run
            _error(
                f"`{late[0]}` is a command: it comes first, before its own flags ({PROG} "
                f"{late[0]} --help)"
            )
            return 2
        print(flags["message"], end="", file=sys.stderr if flags["stderr"] else sys.stdout)
        return int(flags["exit"])
    if args.executor == "local":
        clash = ["--" + n.replace("_", "-") for n in RAY_ONLY if getattr(args, n) is not None]
        if clash:
            verb = "applies" if len(clash) == 1 else "apply"
            _error(f"{' and '.join(clash)} {verb} only to --executor ray")
            return 2
    elif flags["threads"]:
        _error("--threads is for --executor local; a Ray task has the threads of --task-cpus")
        return 2
    say = (lambda _msg: None) if flags["quiet"] else _note
    executor = run = None
    try:
        try:
            # Everything that can refuse the input comes before the folder is created.
            if flags["resume"] is not None:
                run, evolution = RunDir.open(flags["resume"], threads=1)
            else:
                # The executor learns the genomes, not the run itself: one thread.
                evolution = Evolution.from_settings(flags["settings"], threads=1)
                if not flags["unique"]:
                    RunDir.check(flags["out"])  # a taken folder is refused before Ray starts
            if args.executor == "ray":
                executor = RayExecutor(
                    address=args.address,
                    task_cpus=args.task_cpus,
                    batches=args.batches,
                    max_retries=args.max_retries,
                    log=say,
                )
            else:
                executor = LocalExecutor(flags["threads"])
            if flags["resume"] is None:
                run = RunDir.create(flags["out"], evolution, unique=flags["unique"])
        except (RayMissingError, RayUnreachableError) as e:
            _error(str(e))
            return 2
        except KeyboardInterrupt:
            _error("interrupted before the first generation")
            return 130
        except (TwoLinkError, ValueError) as e:
            # Bad input is a ValueError; a TwoLinkError that is none is the machine's (a
            # full disk while the folder is made).
            _error(str(e))
            return 2 if isinstance(e, ValueError) else 1
        except Exception as e:  # Ray could not start or be reached: not the input's fault
            where = f"the Ray cluster at {args.address}" if args.address else "Ray"
            _error(f"cannot start or join {where}: {type(e).__name__}: {e}")
            return 1
        say(
            f"evolve: {evolution.generations} generations × {evolution.population_size} "
            f"individuals × {evolution.trials} trials, seed {evolution.seed}, "
            f"{executor.describe()} → {run.path}"
        )
        started = time.perf_counter()
        try:
            best = drive(evolution, run, executor, log=say)
        except (BatchLostError, TwoLinkError, OSError) as e:
            _report_retries(executor, _note)
            _error(f"{e}")
            _error(
                f"the run stopped after generation {evolution.generation - 1}; "
                f"its checkpoint holds it: continue with --resume {run.path}"
            )
            return 1
        except KeyboardInterrupt:
            _error(
                f"interrupted after generation {evolution.generation - 1}; "
                f"continue with --resume {run.path}"
            )
            return 130
        _report_retries(executor, say)
        runs = sum(r["learning_runs"] for r in evolution.history())
        say(
            f"done in {time.perf_counter() - started:.1f} s: {runs} learning runs; best of the "
            f"last generation {best['genome']} with fitness {best['fitness']} → {run.path}"
        )
        return 0
    finally:
        if executor is not None:
            executor.close()
        if run is not None:
            run.close()
